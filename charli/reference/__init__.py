"""The language reference, made from the registries: every name a script can use, documented.

    from charli.reference import entries, lookup
    for e in entries():                  # a Registry's entries (the default: shipped types and plug-ins)
        print(e.category, e.signature, e.summary)

`entries` reads each registered type's signature, docstring, `thesis` and
`example` (see `charli.types.base.SceneType`), so the reference cannot drift
from what the language accepts. `markdown` writes the docs site's reference
pages (`make docs`), `terminal` prints entries with Rich (`charli doc`).
"""

from .entries import CATEGORIES, PLURAL, Entry, ParamDoc, entries, lookup

__all__ = ["CATEGORIES", "PLURAL", "Entry", "ParamDoc", "entries", "lookup", "ASSETS"]

import os as _os

ASSETS = _os.path.join(_os.path.dirname(__file__), "assets")
"""The folder the examples are run from (`mesh("tetrahedron.obj")` reads its file there)."""
