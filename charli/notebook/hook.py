"""IPython integration: a shell in, kernels displayed as viewers and the `%%charli` magic registered.

Importing this module imports nothing heavy: the widget (anywidget, its
front end) is loaded the first time a kernel is displayed or a cell runs.
"""

from __future__ import annotations

import shlex
from typing import Any


def _bundle(kernel, include=None, exclude=None):
    from .viewer import Viewer

    return Viewer(kernel)._repr_mimebundle_(include=include, exclude=exclude)


class CharliMagics:
    """The `%%charli` cell magic of one shell; it keeps the viewer of each named (or each) cell."""

    def __init__(self, shell) -> None:
        self.shell = shell
        self.viewers: dict[str, Any] = {}

    def _cell_key(self, name: str | None) -> str:
        if name:
            return name
        parent = getattr(getattr(self.shell, "kernel", None), "get_parent", lambda *a: {})()
        cell_id = (parent or {}).get("metadata", {}).get("cellId") if isinstance(parent, dict) else None
        return cell_id or "default"

    def charli(self, line: str, cell: str):
        """%%charli [NAME] [--frame N] [--height PX]: realise and show the cell's script.

        Running a cell again (the same NAME, or the same cell) updates its viewer in place."""
        from .viewer import Viewer

        args = shlex.split(line)
        options: dict[str, Any] = {}
        name = None
        i = 0
        while i < len(args):
            if args[i] in ("--frame", "--height") and i + 1 < len(args):
                options[args[i][2:]] = int(args[i + 1])
                i += 2
            else:
                name = args[i]
                i += 1
        key = self._cell_key(name)
        viewer = self.viewers.get(key)
        if viewer is None:
            viewer = Viewer.from_script(cell, filename=f"<cell {key}>", **options)
            self.viewers[key] = viewer
        else:
            viewer.update_script(cell)
            if "frame" in options:
                viewer.goto(options["frame"])
        return viewer


def register(ip) -> None:
    """Teach an IPython shell to display kernels as viewers and to run `%%charli` cells."""
    formatter = ip.display_formatter.mimebundle_formatter
    formatter.for_type_by_name("charli.kernel.kernel", "Kernel", _bundle)  # (imports nothing now)
    magics = CharliMagics(ip)
    ip.register_magic_function(magics.charli, magic_kind="cell", magic_name="charli")
    ip.user_ns.setdefault("_charli_magics", magics)
