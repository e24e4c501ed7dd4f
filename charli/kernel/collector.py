"""Python's and the C heap's memory managers around the kernel's large builds.

`paused_collector`: the cyclic garbage collector paused while the kernel makes millions of
objects. `give_back`: the C heap's free pages returned to the system after a large build.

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
from functools import lru_cache


@contextmanager
def paused_collector(kept: bool = False):
    """Pause the cyclic garbage collector for the block; restore it after, as the caller had it.

    kept: what the block makes is kept (a load's description and program): it is moved into the
    collector's oldest generation when the block ends (`gc.freeze` then `gc.unfreeze`, which only
    splice lists), not walked by the young generation's collection that would come next, a sixth
    of a 10,000-statement load. Not done when the caller has frozen objects of its own (bench/idioms.py).
    """
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        if kept and not gc.get_freeze_count():
            gc.freeze()
            gc.unfreeze()  # (a caller's frozen objects would be unfrozen too: then left as they were)
        gc.enable()


def give_back() -> bool:
    """Return the C heap's free pages to the system (glibc's `malloc_trim`); False where there is none.

    After a large build (a renderer's first frame of a million instances: its gathered arrays,
    Mesa's shader compiler) glibc keeps the freed memory in its heap, counted in the process's
    resident memory, until something else reuses it. Trimming costs a walk of the heap, a few
    milliseconds, so it is done after such builds only, not every frame.
    """
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True


@lru_cache(maxsize=1)
def _malloc_trim():
    try:
        import ctypes
        import ctypes.util

        name = ctypes.util.find_library("c")
        libc = ctypes.CDLL(name) if name else None
        trim = getattr(libc, "malloc_trim", None)
    except (OSError, AttributeError):
        return None
    if trim is not None:
        trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim
