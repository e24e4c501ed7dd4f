"""`include`: a script's `include "path";` statements in, the files they name found, read, parsed
and placed in the body where they stand.

DESIGN.md §8: `include "path.charli";` stands at the top level or in a
definition's body, and the file's variables, definitions and statements are
placed where it stands, with the scoping of text written there. The resolver
calls `expand` for a body with includes; `Includer` finds and reads the files;
`scene_script` reads a glTF file's node hierarchy as Charli (`Kernel.add_script`
is `charli.lang.declare.plan_add_script`).

- **Where a file is looked for**: a path is taken relative to the folder of
  the file that includes it, then to each folder of `CHARLI_PATH` (separated
  by `os.pathsep`), then to each `--include-dir` (`include_dirs`), in that
  order; an absolute path is itself. `"charli:NAME"` names the file
  `NAME.charli` of the library shipped in the package (`charli/library/`).
  A name with no extension also finds `name.charli`.
- **Each file is read once** per load (its text kept, its Source numbered:
  the n-th file read has offsets from n << `FILE_SHIFT`, so the spans of
  what it holds point into it and errors there name it). An `include` of a
  file already included in the same body or a body around it adds nothing
  (its definitions are visible there already).
- **A cycle is refused**: a file that includes, directly or not, a file on
  the chain of includes that brought it in, with the chain in the message.
- Errors in an included file name that file, line and column, and then the
  include that brought it in (`CharliError.include_chain`).
"""

from __future__ import annotations

import os
import re

import numpy as np

from ..errors import FILE_SHIFT, CharliError, CharliFileError, CharliNameError, Source
from ..scene import description as D
from . import syntax as S
from ..types.assets import Assets
from .lexer import KEYWORDS, quote
from .parser import parse
from .writer import fmt_number

LIBRARY = "charli:"
"""The prefix of a file of the shipped library: `include "charli:shapes";`."""


def library_dir() -> str:
    """The folder of the shipped library (`charli/library/`, package data)."""
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "library")


def env_dirs() -> tuple[str, ...]:
    """The folders of `CHARLI_PATH`, in order."""
    return tuple(d for d in os.environ.get("CHARLI_PATH", "").split(os.pathsep) if d)


class Includer:
    """The files of one load: the script (file 0) and those it includes, by number, read once."""

    def __init__(self, main: Source, include_dirs=(), assets: Assets | None = None) -> None:
        self.table: list[Source] = main.table if main.table is not None else [main]
        self.dirs = tuple(os.fspath(d) for d in include_dirs)
        self.assets = assets if assets is not None else Assets()
        self.sources: dict[str, Source] = {}
        if main.filename not in ("<string>", "") and not main.filename.startswith("<"):
            self.sources[self.key(main.filename)] = main
        self.placed: dict[int, set[str]] = {}

    @staticmethod
    def key(file: str) -> str:
        return file if file.startswith(LIBRARY) else os.path.abspath(file)

    def folders(self, including: Source) -> list[str]:
        name = including.filename
        if name.startswith("<") and self.table and not self.table[0].filename.startswith("<"):
            name = self.table[0].filename  # text added to a script (add_script): the script's folder
        here = (os.path.dirname(os.path.abspath(name)) if not name.startswith("<") and not name.startswith(LIBRARY)
                else library_dir() if name.startswith(LIBRARY) else os.getcwd())
        return [here, *env_dirs(), *self.dirs]

    def find(self, path: str, including: Source) -> tuple[str | None, list[str]]:
        """(the file `path` names, or None; the folders looked in)."""
        names = [path] if os.path.splitext(path)[1] else [path, path + ".charli"]
        if path.startswith(LIBRARY):
            rest = path[len(LIBRARY):]
            names = [rest] if os.path.splitext(rest)[1] else [rest + ".charli"]
            folders = [library_dir()]
        elif os.path.isabs(path):
            folders = [""]
        else:
            folders = self.folders(including)
        for folder in folders:
            for name in names:
                candidate = os.path.join(folder, name)
                if self.assets.exists(candidate):
                    return os.path.abspath(candidate), folders
        return None, folders

    def chain(self, source: Source) -> list[str]:
        """The files from `source` back to the script, along the includes that brought them in."""
        out, src = [], source
        while src is not None and len(out) < 1000:
            out.append(src.filename)
            src = src.included_from[0] if src.included_from else None
        return out

    def source(self, file: str, including: Source, start: int, end: int) -> Source:
        """The Source of a file (read the first time it is asked for); CharliFileError when unreadable."""
        key = self.key(file)
        src = self.sources.get(key)
        if src is not None:
            return src
        try:
            data = self.assets.read(file)
            if os.path.splitext(file)[1].lower() in SCENE_FORMATS:
                text = scene_script(data, file)
            else:
                text = data.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise CharliFileError(f"cannot read the included file {file}: {exc}", including, start, end) from None
        except CharliFileError as err:
            raise CharliFileError(err.message, including, start, end) from None
        shown = file
        if file.startswith(library_dir() + os.sep):
            shown = LIBRARY + os.path.splitext(os.path.relpath(file, library_dir()))[0]
        src = Source.of(text, shown, base=len(self.table) << FILE_SHIFT, table=self.table,
                        included_from=(including, start, end))
        self.table.append(src)
        self.sources[key] = src
        return src

    def already(self, node, file: str) -> bool:
        """Whether `file` is already included in `node`'s body or one around it; notes it in `node`'s."""
        n = node
        while n is not None:
            if file in self.placed.get(id(n), ()):
                return True
            n = n.parent
        self.placed.setdefault(id(node), set()).add(file)
        return False


SCENE_FORMATS = (".glb", ".gltf")
"""Files whose node hierarchy an `include` reads as a model (`scene_script`)."""


def charli_name(text: str, taken: set[str]) -> str:
    """A Charli name for a node's name: other characters made `_`, a leading digit or a keyword
    prefixed, a name already taken numbered (`_2`, `_3`, ...); it is added to `taken`."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", text) or "node"
    if name[0].isdigit() or name in KEYWORDS:
        name = "n_" + name
    base, k = name, 2
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    taken.add(name)
    return name


def _transforms(matrix: np.ndarray, what: str) -> str:
    """Charli transforms written after an item for a TRS matrix: scale, then rotate, then translate."""
    m = np.asarray(matrix, dtype=np.float64)
    t = m[:3, 3]
    basis = m[:3, :3]
    scale = np.linalg.norm(basis, axis=0)
    if np.linalg.det(basis) < 0:
        scale[0] = -scale[0]
    if not (np.abs(scale) > 1e-300).all():
        raise CharliFileError(f"node {what!r} has a transform that flattens it (a zero scale)")
    rotation = basis / scale
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6):
        raise CharliFileError(f"node {what!r} has a sheared transform, which Charli's transforms cannot write")
    from scipy.spatial.transform import Rotation

    rotvec = Rotation.from_matrix(rotation).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    n = lambda v: fmt_number(float(v) + 0.0)  # noqa: E731  (+0.0: no -0)
    out = []
    if not np.allclose(scale, 1.0, rtol=0, atol=1e-15):
        out.append(f"scale({n(scale[0])}, {n(scale[1])}, {n(scale[2])})")
    if angle > 1e-15:
        axis = rotvec / angle
        out.append(f"rotate({n(np.degrees(angle))}, <{n(axis[0])}, {n(axis[1])}, {n(axis[2])}>)")
    if np.any(t != 0.0):
        out.append(f"translate({n(t[0])}, {n(t[1])}, {n(t[2])})")
    return (" " + " ".join(out)) if out else ""


def scene_script(data: bytes, file: str) -> str:
    """The node hierarchy of a glTF/GLB file as Charli: one model named after the file, holding
    an item per root node; a node with children is a model of its own (nested, named after the
    node) whose items are its mesh and its children, each placed by its transform; a node
    without children is its mesh, `mesh("file", "node")`, placed so."""
    from ..types.meshfiles import scene_nodes

    roots = scene_nodes(data, file)
    taken: set[str] = set()
    model = charli_name(os.path.splitext(os.path.basename(file))[0], taken)
    lines = [f"// {os.path.basename(file)}: its node hierarchy, read by `include` (a model per node with children)"]

    def body(node, indent: str) -> list[str]:
        out = []
        inner: set[str] = set()
        names = {id(c): charli_name(c.name, inner) for c in node.children if c.children}
        for c in node.children:
            if c.children:
                out.append(f"{indent}def {names[id(c)]}")
                out.extend(body(c, indent + "    "))
                out.append(f"{indent}end;")
        if node.has_mesh:
            out.append(f"{indent}mesh({quote(file)}, {quote(node.name)});")
        for c in node.children:
            head = names[id(c)] if c.children else f"mesh({quote(file)}, {quote(c.name)})"
            if c.children or c.has_mesh:
                out.append(f"{indent}{head}{_transforms(c.matrix, c.name)};")
        return out

    from ..types.meshfiles import SceneNode

    lines.append(f"def {model}")
    lines.extend(body(SceneNode(model, np.eye(4), False, tuple(roots)), "    "))
    lines.append("end;")
    return "\n".join(lines) + "\n"


def main_source(text: str, filename: str) -> Source:
    """The Source of a script that may include others: file 0 of a table of its own."""
    table: list[Source] = []
    src = Source.of(text, filename, table=table)
    table.append(src)
    return src


# -- placing included files in a body (the resolver calls these) ------------------------------
def expand(resolver, node: D.Node, body: S.Body) -> S.Body:
    """The body with the files it includes placed where the `include`s stand (DESIGN.md §8);
    `resolver` is the `charli.lang.resolve.Resolver` resolving it (its errors and includer).

    An include among the variables (section "head") places the file's variables there, its
    definitions before the body's own and its statements before the body's own; one among
    the definitions places its definitions there and its statements first; one among the
    statements places its statements there. Variables of a later include follow the
    body's own (a variable is visible from its declaration on, and all come first).
    """
    if resolver.includer is None:  # (resolved without `read_description`: the script made file 0)
        if resolver.source.table is None:
            resolver.source = main_source(resolver.source.text, resolver.source.filename)
        resolver.includer = Includer(resolver.source)
    own_file = D.file_index(node.start)
    bodies = []
    for inc in body.includes:
        bodies.append((inc, included_body(resolver, node, inc)))
        if D.file_index(inc.start) == own_file:  # (not the includes of an included file)
            got = bodies[-1][1]
            added = (len(got.vars), len(got.defs), len(got.stmts)) if got is not None else (0, 0, 0)
            node.includes.append(D.Include(inc.path, resolver.found_files.get(id(inc), inc.path), inc.section,
                                           inc.position, inc.comments, added, inc.start, inc.end))

    def placed(own: list, section: str, field: str, before: tuple, after: tuple) -> list:
        out: list = []
        for inc, got in bodies:
            if got is not None and inc.section in before:
                out.extend(getattr(got, field))
        i = 0
        for inc, got in bodies:
            if inc.section == section:
                out.extend(own[i:inc.position])
                i = max(i, inc.position)
                if got is not None:
                    out.extend(getattr(got, field))
        out.extend(own[i:])
        for inc, got in bodies:
            if got is not None and inc.section in after:
                out.extend(getattr(got, field))
        return out

    controls = list(body.controls)
    for inc, got in bodies:
        if got is not None and got.controls:
            if node.parent is not None:
                c = got.controls[0]
                resolver.error(CharliNameError, "`control` declarations belong at the top of the script: "
                           "this file is included inside a definition", c.start, c.end)
            else:
                controls.extend(got.controls)
    return S.Body(vars=placed(body.vars, "head", "vars", (), ("defs", "stmts")),
                  controls=controls,
                  defs=placed(body.defs, "defs", "defs", ("head",), ("stmts",)),
                  stmts=placed(body.stmts, "stmts", "stmts", ("head", "defs"), ()),
                  end_comments=body.end_comments)

def included_body(resolver, node: D.Node, inc: S.IncludeStmt) -> S.Body | None:
    """The parsed body of the file an include names, its own includes placed; None (the error
    recorded) when it cannot be found, read or parsed, or when it adds nothing."""
    includer = resolver.includer
    including = resolver.source.at(inc.start)
    file, looked = includer.find(inc.path, including)
    if file is None:
        where = ", ".join(f or "/" for f in dict.fromkeys(looked)) or "nowhere"
        resolver.error(CharliFileError, f"cannot find the file to include {inc.path!r} (looked in {where})",
                   inc.start, inc.end, hint="CHARLI_PATH and --include-dir add folders to look in")
        return None
    resolver.found_files[id(inc)] = file
    chain = includer.chain(including)
    names = [os.path.abspath(f) if not f.startswith("<") and not f.startswith("charli:") else f for f in chain]
    if includer.key(file) in [includer.key(n) for n in names]:
        shown = " -> ".join([*reversed(chain), file])
        resolver.error(CharliFileError, f"include cycle: {shown}", inc.start, inc.end,
                   hint="a file cannot include itself, directly or through the files it includes")
        return None
    if includer.already(node, includer.key(file)):
        return None
    try:
        src = includer.source(file, including, inc.start, inc.end)
    except CharliError as err:
        resolver.errors.append(err)
        return None
    before = len(resolver.errors)
    tree = parse(src, resolver.errors)
    if len(resolver.errors) > before:
        return None
    body = tree.body
    if body.includes:
        body = expand(resolver, node, body)
    return body
