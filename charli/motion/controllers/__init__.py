"""The shipped high-level motion controllers (DESIGN.md §4), one module each.

    attachment   an object that changes parent at given times (Ostby)
"""

from __future__ import annotations

from .attachment import Attachment

SHIPPED: list = [Attachment]
