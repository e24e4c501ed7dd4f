"""Pausing Python's cyclic garbage collector while the kernel makes millions of objects.

Loading a script, traversing it and reading its attributes each allocate
millions of small objects (tokens, syntax and description nodes, compiled
pieces, records, parameter tuples) and leave no cyclic garbage. Each time
the allocations pass the collector's threshold it walks every live object —
the whole scene — so on a million-record scene the collector, not the work,
took half the time of a load or a full traversal. Reference counting frees
everything as usual while it is paused.
"""

from __future__ import annotations

import gc
from contextlib import contextmanager


@contextmanager
def paused_collector():
    """Pause the cyclic garbage collector for the block; restore it after, as the caller had it."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
