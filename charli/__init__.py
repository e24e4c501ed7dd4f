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
           "CharliFileError"]
__version__ = "0.1.0"
