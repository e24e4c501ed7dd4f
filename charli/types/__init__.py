"""The scene data types shipped with Charli: primitives, attributes, transforms, builtins.

`SHIPPED` lists every shipped type class (primitives, then transforms, then
attributes); `Registry.default()` registers them on each new kernel.
"""

from __future__ import annotations

from .attributes import SHIPPED as _ATTRIBUTES
from .primitives import SHIPPED as _PRIMITIVES
from .transforms import SHIPPED as _TRANSFORMS

SHIPPED: tuple = (*_PRIMITIVES, *_TRANSFORMS, *_ATTRIBUTES)
