"""The shipped high-level motion controllers (DESIGN.md §4), one module each."""

from __future__ import annotations

SHIPPED: list = []
