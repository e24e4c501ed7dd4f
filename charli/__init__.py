"""Charli: an animation kernel and script language.

    import charli
    k = charli.load("scene.charli")     # or charli.loads(source)
    k.goto_frame(12)
    print(k.realisation.listing())
"""

from .errors import (CharliArityError, CharliBudgetError, CharliError, CharliErrors, CharliEvaluationError,
                     CharliFileError, CharliNameError, CharliSyntaxError)
from .kernel.kernel import Kernel, load, loads
from .kernel.registry import Registry

__all__ = ["load", "loads", "Kernel", "Registry", "CharliError", "CharliErrors", "CharliSyntaxError",
           "CharliNameError", "CharliArityError", "CharliEvaluationError", "CharliBudgetError",
           "CharliFileError", "show"]
__version__ = "0.1.0"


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
