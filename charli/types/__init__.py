"""The scene data types shipped with Charli: primitives, attributes, transforms, operations.

`SHIPPED` lists every shipped type class (primitives, then transforms, then
attributes, then mesh operations; soft objects among the primitives); `Registry.default()` registers them on each
new kernel. Builtins live in `charli.types.builtins`.
"""

from __future__ import annotations

from .attributes import SHIPPED as _ATTRIBUTES
from .consumers import SHIPPED_CONSUMERS as _CONSUMERS
from .operations import SHIPPED_OPERATIONS as _OPERATIONS
from .primitives import SHIPPED as _PRIMITIVES
from .softobjects import SHIPPED_SOFT as _SOFT
from .transforms import SHIPPED as _TRANSFORMS

SHIPPED: tuple = (*_PRIMITIVES, *_SOFT, *_CONSUMERS, *_TRANSFORMS, *_ATTRIBUTES, *_OPERATIONS)
