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

import math

from ..errors import BOM
from ..motion.track import ControllerTrack, InterpFn, InterpolatorTrack
from ..scene import description as D
from . import syntax as S
from .lexer import quote

WIDTH = 100
INDENT = "    "

_PREC = {"|": 1, "&": 2, "=": 3, "neq": 3, "<": 4, ">": 4, "leq": 4, "geq": 4,
         "+": 5, "-": 5, "*": 6, "/": 6, "%": 6, "^": 8}
_UNARY = 7
_ATOM = 9
_WORD_OPS = {"neq", "leq", "geq"}


def fmt_number(v: float) -> str:
    """Shortest form: 12, 0.5, -0.25, 1e-07, -0."""
    if not math.isfinite(v):
        raise ValueError(f"cannot write the non-finite number {v!r} as Charli")
    if v == int(v) and abs(v) < 1e16:
        return "-0" if v == 0 and math.copysign(1.0, v) < 0 else str(int(v))  # (-0 keeps its sign)
    text = repr(v)
    return text.replace("e+", "e")


def _prec(e: S.Expr) -> int:
    if hasattr(e, "as_charli"):  # a track written as what it stands for (a valuator: its number)
        e = e.as_charli()
    t = type(e)
    if t is S.Binary:
        return _PREC[e.op]
    if t is S.Unary:
        return _UNARY
    if t is S.Number and (e.value < 0 or (e.value == 0 and math.copysign(1, e.value) < 0)):
        return _UNARY
    return _ATOM


def write_expr(e: S.Expr, indent: str = "") -> str:
    """One expression as Charli source (long interpolations break over lines at `indent`)."""
    t = type(e)
    if t is S.Number:
        return fmt_number(e.value)
    if t is S.String:
        return quote(e.value)
    if t is D.VarRef or t is S.Name:
        return e.name if t is D.VarRef else e.id
    if t is S.Pseudo:
        return e.id
    if t is S.Point:
        return f"<{_part(e.x, 5, indent)}, {_part(e.y, 5, indent)}, {_part(e.z, 5, indent)}>"
    if t is S.Binary:
        return _binary(e, indent)
    if t is S.Unary:
        operand = e.operand
        if e.op == "-" and type(operand) is S.Number:
            return f"-({write_expr(operand, indent)})"  # keep it distinct from the number -n
        inner = _part(operand, _UNARY, indent)
        sep = " " if e.op == "-" and inner.startswith("-") else ""
        return f"{e.op}{sep}{inner}"
    if t is D.BuiltinCall or t is S.CallExpr:
        return f"{e.name}({_args(e.args, indent)})"
    if t is D.ModelValue:
        return e.name if e.args is None else f"{e.name}({_args(e.args, indent)})"
    if t is InterpolatorTrack or t is S.Interp:
        return _interp(e, indent)
    if t is ControllerTrack or t is S.ChannelRef:
        name = e.name if t is ControllerTrack else e.controller
        index = "" if e.index is None else f"[{write_expr(e.index, indent)}]"
        return f"{name}.{e.channel}{index}"
    if hasattr(e, "as_charli"):  # a track written as what it stands for (a valuator: its number)
        return write_expr(e.as_charli(), indent)
    raise TypeError(f"cannot write {type(e).__name__}")


def _binary(e: S.Binary, indent: str) -> str:
    """`left op right`; a left-deep chain that needs no parentheses (`1 + 2 + ... + n`) written
    from its innermost left operand out, without recursion down it."""
    chain = [e]
    while e.op != "^" and type(e.left) is S.Binary and _PREC[e.left.op] >= _PREC[e.op]:
        e = e.left
        chain.append(e)
    p = _PREC[e.op]
    parts = [_part(e.left, p + 1 if e.op == "^" else p, indent)]  # (`^` is right-associative)
    for b in reversed(chain):
        p = _PREC[b.op]
        parts.append(f" {b.op} {_part(b.right, p if b.op == '^' else p + 1, indent)}")
    return "".join(parts)


def _part(e: S.Expr, min_prec: int, indent: str) -> str:
    text = write_expr(e, indent)
    return f"({text})" if _prec(e) < min_prec else text


def _args(args: list[S.Expr] | None, indent: str) -> str:
    return ", ".join(write_expr(a, indent) for a in args or ())


def _cue(c: S.Cue, indent: str) -> str:
    value = write_expr(c.value, indent)
    time = write_expr(c.time, indent)
    if c.unit == "frame":
        return f"{value} at frame {time}"
    if time.startswith("frame"):  # `at frame - 1 sec` would read as a frame cue
        time = f"({time})"
    return f"{value} at {time} sec"


def _fn(f: InterpFn | S.FnSpec, indent: str) -> str:
    return f.name if not f.args else f"{f.name}({_args(f.args, indent)})"


def _interp(e, indent: str) -> str:
    inner = indent + INDENT
    parts = [_cue(e.cues[0], inner)]
    for f, c in zip(e.fns, e.cues[1:]):
        cue = _cue(c, inner)
        fn = _fn(f, inner)
        if not f.args and cue.startswith("("):  # `ease (a + b) - 1` would read as arguments
            fn += "()"
        parts.append(f"{fn} {cue}")
    one_line = "{ " + " ".join(parts) + " }"
    if len(one_line) + len(indent) <= WIDTH and "\n" not in one_line:
        return one_line
    return "{\n" + "".join(f"{inner}{p}\n" for p in parts) + indent + "}"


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

    def line(self, text: str, indent: str, comments: S.Comments | None = None) -> None:
        if comments is not None:
            self.comments(comments.leading, indent)
        trailing = f"  {comments.trailing}" if comments is not None and comments.trailing else ""
        self.lines.append(f"{indent}{text}{trailing}")


def _modifier(m: D.Modifier, indent: str) -> str:
    return m.name if m.args is None else f"{m.name}({_args(m.args, indent)})"


def _cast_parts(c: D.Cast | None, indent: str) -> list[str]:
    parts: list[str] = []
    while c is not None:
        parts.append(f"cast to {c.target}")
        parts.extend(_modifier(m, indent) for m in c.modifiers)
        c = c.next
    return parts


def _call_item(item, indent: str) -> str:
    inner = indent + INDENT
    head = item.name if item.args is None else f"{item.name}({_args(item.args, inner)})"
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
        out.line("end;", indent, S.Comments([], item.comments.trailing))
    elif t is D.For:
        out.comments(item.comments.leading, indent)
        out.lines.append(f"{indent}for {item.name} = {write_expr(item.first, indent)} to "
                         f"{write_expr(item.last, indent)}")
        _items(item.body, out, indent + INDENT)
        out.comments(item.end_comments, indent + INDENT)
        out.line("end;", indent, S.Comments([], item.comments.trailing))
    else:
        raise TypeError(f"cannot write item {t.__name__}")


def _condition(e: S.Expr, indent: str) -> str:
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
        out.line(f"control {c.name} = {c.kind_name}({_args(c.args, indent)});", indent, c.comments)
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
    out.line("end;", indent, S.Comments([], node.comments.trailing))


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
