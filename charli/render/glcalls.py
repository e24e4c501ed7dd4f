"""GL calls the gl renderer needs that moderngl does not offer, made through ctypes on the current context.

In: nothing (the current context is the one moderngl made). Out: `gl_functions()`, the pair
(flush, copy_depth), or (None, None) where libGL cannot be loaded.
"""

from __future__ import annotations


def gl_functions():
    """glFlush and a depth blit of the current context, or None each, through ctypes: moderngl offers
    neither. Without a flush Mesa starts drawing only when the picture is read, so nothing overlaps;
    moderngl's copy_framebuffer blits depth only alongside each colour attachment, and a shadow map
    has none (a colour attachment of its size would be written by every shadow pass)."""
    import ctypes
    import ctypes.util

    try:
        lib = ctypes.CDLL(ctypes.util.find_library("GL") or "libGL.so.1")
        flush, bind, blit = lib.glFlush, lib.glBindFramebuffer, lib.glBlitFramebuffer
    except (OSError, AttributeError):
        return None, None
    flush.restype = bind.restype = blit.restype = None
    flush.argtypes = []
    bind.argtypes = [ctypes.c_uint, ctypes.c_uint]
    blit.argtypes = [ctypes.c_int] * 8 + [ctypes.c_uint, ctypes.c_uint]

    def copy_depth(dst, src, size: int) -> None:
        """The depth of framebuffer `src` into `dst` (both size x size)."""
        bind(0x8CA8, src.glo)          # GL_READ_FRAMEBUFFER
        bind(0x8CA9, dst.glo)          # GL_DRAW_FRAMEBUFFER
        blit(0, 0, size, size, 0, 0, size, size, 0x100, 0x2600)   # GL_DEPTH_BUFFER_BIT, GL_NEAREST

    return flush, copy_depth
