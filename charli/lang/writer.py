"""Writer: a scene description in, canonical Charli source out.

It works from the description, not the original text, so edits made through
the kernel API show in what it writes; comments attached to items come along.
The canonical form: four spaces of indent per level; a body's variables, then
its definitions, then its statements; `name(a, b)` with no space inside the
parentheses; numbers in shortest form; points as `<x, y, z>`; a statement
longer than the line width puts each modifier on a line of its own, and a long
interpolation puts each cue on its own line. Comments found inside a statement
are written on their own lines before it.

For every description `d`: `parse(write(d)) == d` and
`write(parse(write(d))) == write(d)` (tests/lang/test_roundtrip.py).
"""

from __future__ import annotations

from ..errors import BOM
from ..scene import description as D
from ..scene.expr import INDENT, WIDTH, Expr, fmt_number, quote, write_args, write_expr  # noqa: F401  (the writer's)

# ---------------------------------------------------------------------------- statements


class _Out:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def comments(self, texts: list[str], indent: str) -> None:
        """Each comment at the indent; a block comment's later lines as written (indenting them
        too would move them further at each writing: `charli fmt` run twice would differ)."""
        for text in texts:
            first, *rest = text.split("\n")
            self.lines.append(f"{indent}{first}" if first else "")
            self.lines.extend(rest)

    def line(self, text: str, indent: str, comments: D.Comments | None = None) -> None:
        if comments is not None:
            self.comments(comments.leading, indent)
        trailing = f"  {comments.trailing}" if comments is not None and comments.trailing else ""
        self.lines.append(f"{indent}{text}{trailing}")


def _modifier(m: D.Modifier, indent: str) -> str:
    return m.name if m.args is None else f"{m.name}({write_args(m.args, indent)})"


def _cast_parts(c: D.Cast | None, indent: str) -> list[str]:
    parts: list[str] = []
    while c is not None:
        parts.append(f"cast to {c.target}")
        parts.extend(_modifier(m, indent) for m in c.modifiers)
        c = c.next
    return parts


def _call_item(item, indent: str) -> str:
    inner = indent + INDENT
    head = item.name if item.args is None else f"{item.name}({write_args(item.args, inner)})"
    mods = [_modifier(m, inner) for m in getattr(item, "modifiers", ())]
    mods += _cast_parts(getattr(item, "cast", None), inner)
    one_line = " ".join([head, *mods])
    if len(one_line) + len(indent) <= WIDTH or not mods:
        return one_line
    # one modifier a line; `cast to` starts a line of its own
    lines = [head]
    for m in mods:
        lines.append(inner + m)
    return "\n".join(lines)


def _item(item: D.Item, out: _Out, indent: str) -> None:
    t = type(item)
    if t in (D.Instance, D.PrimitiveItem, D.TransformItem, D.AttributeItem):
        out.line(_call_item(item, indent) + ";", indent, item.comments)
    elif t is D.Assign:
        out.line(f"{item.name} = {write_expr(item.value, indent)};", indent, item.comments)
    elif t is D.Prototype:
        out.line(f"prototype {_call_item(item.item, indent)};", indent, item.comments)
    elif t is D.If:
        out.comments(item.comments.leading, indent)
        out.lines.append(f"{indent}if {_condition(item.condition, indent)}")
        _items(item.then, out, indent + INDENT)
        if item.orelse is not None:
            out.lines.append(f"{indent}else")
            _items(item.orelse, out, indent + INDENT)
        out.comments(item.end_comments, indent + INDENT)
        out.line("end;", indent, D.Comments([], item.comments.trailing))
    elif t is D.For:
        out.comments(item.comments.leading, indent)
        out.lines.append(f"{indent}for {item.name} = {write_expr(item.first, indent)} to "
                         f"{write_expr(item.last, indent)}")
        _items(item.body, out, indent + INDENT)
        out.comments(item.end_comments, indent + INDENT)
        out.line("end;", indent, D.Comments([], item.comments.trailing))
    else:
        raise TypeError(f"cannot write item {t.__name__}")


def _condition(e: Expr, indent: str) -> str:
    text = write_expr(e, indent)
    return text if text.startswith("(") and _balanced_outer(text) else f"({text})"


def _balanced_outer(text: str) -> bool:
    """True when the first `(` of `text` closes at its last character."""
    depth = 0
    for i, ch in enumerate(text):
        depth += ch == "("
        depth -= ch == ")"
        if depth == 0:
            return i == len(text) - 1
    return False


def _items(items: list[D.Item], out: _Out, indent: str) -> None:
    for item in items:
        _item(item, out, indent)


def _include(inc: D.Include, out: _Out, indent: str) -> None:
    out.line(f"include {quote(inc.path)};", indent, inc.comments)


def _node_body(node: D.Node, out: _Out, indent: str, foreign) -> None:
    # what an `include` placed is written as the include, never inlined (DESIGN.md §8)
    def mine(x) -> bool:
        return not foreign(x)

    variables = [v for v in node.variables if mine(v)]
    controls = [c for c in node.controls if mine(c)]
    definitions = [d for d in node.definitions if mine(d)]
    items = [it for it in node.items if mine(it)]
    at = {section: sorted((inc for inc in node.includes if inc.section == section), key=lambda i: i.position)
          for section in ("head", "defs", "stmts")}

    def includes(section: str, before: int | None) -> None:
        pending = at[section]
        while pending and (before is None or pending[0].position <= before):
            _include(pending.pop(0), out, indent)

    for i, v in enumerate(variables):
        includes("head", i)
        init = f" = {write_expr(v.init, indent)}" if v.init is not None else ""
        out.line(f"var {v.name}{init};", indent, v.comments)
    wrote_head = bool(at["head"])
    includes("head", None)
    for c in controls:
        out.line(f"control {c.name} = {c.kind_name}({write_args(c.args, indent)});", indent, c.comments)
    if (controls and (definitions or items)) or (node.parent is None and wrote_head and definitions):
        out.lines.append("")
    for i, d in enumerate(definitions):
        includes("defs", i)
        _definition(d, out, indent, foreign)
        if node.parent is None:
            out.lines.append("")
    includes("defs", None)
    for i, item in enumerate(items):
        includes("stmts", i)
        _item(item, out, indent)
    includes("stmts", None)
    out.comments(node.end_comments, indent)


def _definition(node: D.Node, out: _Out, indent: str, foreign) -> None:
    out.comments(node.comments.leading, indent)
    params = f"({', '.join(p.name for p in node.params)})" if node.params else ""
    out.lines.append(f"{indent}def {node.name}{params}")
    inner = indent + INDENT
    _node_body(node, out, inner, foreign)
    if node.limit is not None:
        out.lines.append(f"{inner}limit {write_expr(node.limit, inner)};")
    out.line("end;", indent, D.Comments([], node.comments.trailing))


def write(description: D.Description | D.Node) -> str:
    """The whole description as canonical Charli source, ending with a newline; what an `include`
    placed is written as the `include` (and the text begins with a byte-order mark when the
    description was read from text that had one)."""
    if isinstance(description, D.Description):
        root, foreign = description.root, description.from_include
    else:
        root, foreign = description, (lambda x: D.file_index(x.start) != 0)
    out = _Out()
    _node_body(root, out, "", foreign)
    while out.lines and out.lines[-1] == "":
        out.lines.pop()
    text = "\n".join(out.lines) + "\n" if out.lines else ""
    source = getattr(description, "source", None)
    return BOM + text if getattr(source, "bom", False) else text
