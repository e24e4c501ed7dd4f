"""Edits of a node's declarations: definitions and variables inserted and removed, and a script
added to the top level (`Kernel.add_script`).

As `charli.lang.edit`: a request in, reversible changes out, checked before
anything changes. A new name must not change what any name already written
means: it may not repeat a name the node declares, nor any name used in the
node's body or the bodies nested in it (conservative: a use that the new
declaration would capture is refused along with some it would not). A
variable's initialiser sees the variables declared before it, as the
resolver's does; a definition or variable still used cannot be removed.
"""

from __future__ import annotations

import re

import os

from ..errors import FILE_SHIFT, CharliError, CharliErrors, CharliNameError, Source
from ..scene import description as D
from ..scene import expr as E
from ..scene.expr import quote, walk_expr
from . import syntax as S
from .changes import Change, Delete, Insert
from .edit import as_expression, as_text
from .places import as_index, require_member, stages
from .include import Includer
from .lexer import KEYWORDS
from .parser import parse
from .resolve import Resolver, Scope, resolve_snippet, scope_for


def names_used(node: D.Node) -> set[str]:
    """Every name written in a node's body and the bodies nested in it (statements, modifiers, values)."""
    out: set[str] = set()
    for n in node.walk():
        for it in n.walk_items():
            name = getattr(it, "name", None)
            if isinstance(name, str):
                out.add(name)
            for s in stages(it) if isinstance(it, (D.Instance, D.PrimitiveItem)) else ():
                out.update(m.name for m in s.modifiers)
        for where, e in n.exprs():
            if type(where) is D.Control:  # (a controller's arguments are its own, not the body's)
                continue
            for sub in walk_expr(e):
                name = getattr(sub, "name", None)
                if isinstance(name, str):
                    out.add(name)
                for f in getattr(sub, "fns", ()):
                    out.add(f.name)
    return out


def _check_new_name(node: D.Node, name: str, what: str) -> None:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise CharliNameError(f"{name!r} is not a name: a letter or `_`, then letters, digits or `_`")
    if name in KEYWORDS:
        raise CharliNameError(f"`{name}` is a keyword of Charli: it cannot name {what}")
    declared = ({p.name for p in node.params} | {v.name for v in node.variables} | {d.name for d in node.definitions}
                | {c.name for c in node.controls})
    if name in declared:
        raise CharliNameError(f"`{name}` is already declared in `{node.path or '<script>'}`")
    if name in names_used(node):
        # (conservative: a use of the name that meant something else would mean the new one when the script is
        # read again)
        raise CharliNameError(f"`{name}` is already used in `{node.path or '<script>'}`: a new {what} of that name "
                              "would change what those uses mean", hint="choose another name")


def plan_insert_variable(description, registry, node: D.Node, name: str, init=None,
                         index: int = -1) -> tuple[list[Change], D.Variable]:
    """Declare a variable in a node (after its others when -1), with an optional initialiser."""
    require_member(description, node, D.Node)
    _check_new_name(node, name, "variable")
    index = len(node.variables) if as_index(index) < 0 else index
    if index > len(node.variables):
        raise CharliError(f"`{node.path or '<script>'}` has {len(node.variables)} variable(s): insert at 0 to "
                          f"{len(node.variables)}")
    var = D.Variable(name, None, node)
    if init is not None:
        var.init = as_expression(init, node, registry)
        before = node.variables[:index]
        for sub in walk_expr(var.init):
            if type(sub) is E.VarRef and type(sub.binding) is D.Variable and sub.binding.node is node \
                    and not any(sub.binding is v for v in before):
                raise CharliNameError(f"`{name}` would be declared before `{sub.name}`, so its initialiser cannot "
                                      "read it")
    return [Insert(node=node, container=node.variables, index=index, element=var)], var


def _uses(description: D.Description, thing, skip: D.Node | None = None) -> list:
    """Where a variable or a definition is used (outside `skip`, the definition itself)."""
    found: list = []
    for n in description.nodes():
        if skip is not None and _inside(n, skip):
            continue
        for it in n.walk_items():
            if (type(it) is D.Instance and it.model is thing) or (type(it) is D.Assign and it.target is thing):
                found.append(it)
        for where, e in n.exprs():
            if type(where) is D.Control:  # (a controller's arguments are its own, not the body's)
                continue
            for sub in walk_expr(e):
                if (type(sub) is E.VarRef and sub.binding is thing) or \
                        (type(sub) is E.ModelValue and sub.model is thing):
                    found.append(where)
    return found


def _inside(node: D.Node, outer: D.Node) -> bool:
    while node is not None:
        if node is outer:
            return True
        node = node.parent
    return False


def plan_remove_variable(description, var: D.Variable) -> list[Change]:
    """Take out a variable that nothing reads or assigns."""
    require_member(description, var, D.Variable)
    if _uses(description, var):
        raise CharliNameError(f"`{var.name}` is still used: remove its uses first")
    node = var.node
    index = next(i for i, v in enumerate(node.variables) if v is var)
    return [Delete(node=node, container=node.variables, index=index, element=var)]


def resolve_definition(text: str, node: D.Node, registry) -> D.Node:
    """A definition written as Charli (`def m(a) cube(a); end`), resolved in the scope of a node's body."""
    def resolve_it(r: Resolver, d: S.Definition):
        scope = scope_for(node)
        child = D.Node(d.name, node, comments=d.comments)
        scope.names[d.name] = child  # a definition sees itself (recursion) and its siblings
        inner = Scope(scope, child)
        for i, pname in enumerate(d.params):
            param = D.Parameter(pname, i, child)
            if r.declare(inner, pname, param, d.start, d.end):
                child.params.append(param)
        r.body(child, d.body, inner)
        if d.limit is not None:
            child.limit = r.limit_expr(d.limit, inner)
        r.check_model_arguments()
        return child

    text = as_text(text).rstrip()
    text = text if text.endswith(";") else text + ";"

    def read(parser):
        if parser.kinds[parser.i] != "def":
            raise parser.error("expected a definition: `def name ... end;`")
        return parser.definition()

    return resolve_snippet(text, "<edit>", registry, read, "write one definition here", resolve_it)


def plan_insert_definition(description, registry, node: D.Node, text: str,
                           index: int = -1) -> tuple[list[Change], D.Node]:
    """Define a model (written as Charli) inside a node, after its others when -1."""
    require_member(description, node, D.Node)
    probe = resolve_definition(text, node, registry)
    _check_new_name(node, probe.name, "definition")
    index = len(node.definitions) if as_index(index) < 0 else index
    if index > len(node.definitions):
        raise CharliError(f"`{node.path or '<script>'}` has {len(node.definitions)} definition(s): insert at 0 to "
                          f"{len(node.definitions)}")
    return [Insert(node=node, container=node.definitions, index=index, element=probe)], probe


def plan_remove_definition(description, target: D.Node) -> list[Change]:
    """Take out a definition that nothing outside it instances or passes."""
    require_member(description, target, D.Node)
    if target.parent is None:
        raise CharliError("the script itself cannot be removed")
    for n in target.walk():
        used = _uses(description, n, skip=target)
        if used:
            raise CharliNameError(f"`{n.path}` is still used: remove its uses first")
    parent = target.parent
    index = next(i for i, d in enumerate(parent.definitions) if d is target)
    return [Delete(node=parent, container=parent.definitions, index=index, element=target)]


def is_path(source_or_path) -> bool:
    """Whether `add_script` was given a file rather than Charli text: an `os.PathLike`, or a str
    with no `;` or line break that ends in `.charli` or names a file."""
    if isinstance(source_or_path, os.PathLike):
        return True
    text = str(source_or_path)
    return ";" not in text and "\n" not in text and (text.endswith(".charli") or os.path.isfile(text))


def plan_add_script(description, registry, source_or_path) -> list:
    """The changes that add a script to a description's top level (`Kernel.add_script`).

    A file is added as an `include` of it after the script's own statements; Charli text is
    resolved in the scope of the script (so it may use the script's models and variables) and
    its variables, definitions and statements are added after the script's own, as if written
    there. A name the script already declares is refused; so are controllers (declared only
    when a script is loaded)."""
    root = description.root
    main = description.source
    if main is None or main.table is None:
        raise CharliError("this scene description was not read from a script: add_script needs one")
    includer = Includer(main, description.include_dirs, description.assets)
    for inc in root.includes:
        includer.placed.setdefault(id(root), set()).add(includer.key(inc.file))
    if is_path(source_or_path):
        path = os.path.abspath(os.fspath(source_or_path))
        if not main.filename.startswith("<"):  # written relative to the script, as a user would
            path = os.path.relpath(path, os.path.dirname(os.path.abspath(main.filename)))
        text, name, included_from = f"include {quote(path)};", "<add_script>", None
    else:
        text, name, included_from = str(source_or_path), "<add_script>", None
    table = main.table
    src = Source.of(text, name, base=len(table) << FILE_SHIFT, table=table, included_from=included_from)
    table.append(src)
    errors: list[CharliError] = []
    tree = parse(src, errors)
    temp = D.Node(None, start=src.base)
    if not errors:
        outer = scope_for(root)
        Resolver(main, registry, errors, includer=includer).body(temp, tree.body, Scope(outer, temp))
        for thing in (*temp.definitions, *temp.variables):
            if outer.names.get(thing.name) is not None:
                errors.append(CharliNameError(f"`{thing.name}` is already declared in the script", main,
                                              thing.start, thing.start + len(thing.name)))
        if temp.controls:
            c = temp.controls[0]
            errors.append(CharliNameError("add_script cannot add a controller: declare it in the script",
                                          main, c.start, c.end))
    if errors:
        raise errors[0] if len(errors) == 1 else CharliErrors(errors)
    changes = []
    for v in temp.variables:
        v.node = root
        changes.append(Insert(node=root, container=root.variables, index=len(root.variables) + len(changes),
                              element=v))
    n = len(root.definitions)
    for i, d in enumerate(temp.definitions):
        d.parent = root
        changes.append(Insert(node=root, container=root.definitions, index=n + i, element=d))
    n = len(root.items)
    for i, item in enumerate(temp.items):
        changes.append(Insert(node=root, container=root.items, index=n + i, element=item, items=(item,)))
    own = sum(1 for it in root.items if not description.from_include(it))
    for i, inc in enumerate(temp.includes):
        inc.section, inc.position = "stmts", own
        changes.append(Insert(node=root, container=root.includes, index=len(root.includes) + i, element=inc))
    return changes
