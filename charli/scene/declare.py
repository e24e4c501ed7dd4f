"""Edits of a node's declarations: definitions and variables inserted and removed.

As `charli.scene.edit`: a request in, reversible changes out, checked before
anything changes. A new name must not change what any name already written
means: it may not repeat a name the node declares, nor any name used in the
node's body or the bodies nested in it (conservative: a use that the new
declaration would capture is refused along with some it would not). A
variable's initialiser sees the variables declared before it, as the
resolver's does; a definition or variable still used cannot be removed.
"""

from __future__ import annotations

import re

from ..errors import CharliError, CharliNameError
from ..lang import syntax as S
from . import expr as E
from ..lang.lexer import KEYWORDS
from ..lang.resolve import Resolver, Scope, resolve_snippet, scope_for
from .expr import walk_expr
from . import description as D
from .edit import Change, Delete, Insert, as_index, as_text, as_expression, require_member, stages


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
                if (type(sub) is E.VarRef and sub.binding is thing) or (type(sub) is E.ModelValue and sub.model is thing):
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
