"""Charli: an animation kernel and script language.

    import charli
    k = charli.load("scene.charli")     # or charli.loads(source)
    k.goto_frame(12)
    print(k.realisation.listing())

The kernel (`load`, `loads`, `Kernel`, `Registry`) is imported when first
named, so that a command that needs less of it (`charli check`) starts sooner.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .errors import (CharliArityError, CharliBudgetError, CharliError, CharliErrors, CharliEvaluationError,
                     CharliFileError, CharliNameError, CharliSyntaxError)

if TYPE_CHECKING:
    from .kernel.kernel import Kernel, load, loads
    from .kernel.registry import Registry

__all__ = ["load", "loads", "Kernel", "Registry", "CharliError", "CharliErrors", "CharliSyntaxError",
           "CharliNameError", "CharliArityError", "CharliEvaluationError", "CharliBudgetError",
           "CharliFileError", "show"]
__version__ = "0.1.0"

_LAZY = {"load": "kernel", "loads": "kernel", "Kernel": "kernel", "Registry": "registry"}


def __getattr__(name: str):
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module 'charli' has no attribute {name!r}")
    from importlib import import_module

    value = getattr(import_module(f".kernel.{where}", __name__), name)
    globals()[name] = value  # (found directly from now on)
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


def show(kernel, **options) -> None:
    """Display a kernel inline in a notebook as an interactive viewer (`charli[jupyter]`)."""
    from .notebook import show as _show

    _show(kernel, **options)


def load_ipython_extension(ip) -> None:
    """`%load_ext charli`: kernels display as viewers, and the `%%charli` cell magic."""
    from .notebook.hook import register

    register(ip)


def _in_ipython() -> None:
    """Under IPython, `import charli` alone makes kernels display as viewers and adds `%%charli`
    (registering costs nothing: the widget is imported when a kernel is first shown)."""
    import sys

    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    if shell is not None and hasattr(shell, "display_formatter"):
        load_ipython_extension(shell)


_in_ipython()
