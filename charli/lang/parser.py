"""Parser: tokens in, a syntax tree (`charli.lang.syntax`) out.

Hand-written recursive descent with precedence climbing for expressions. A
parser generator was measured first: Lark's LALR parser with an inline
transformer reads a similar grammar at about 0.3 MB/s here, five times short of
the 1.5 MB/s goal (bench/parse.py); a descent parser over one compiled token
regex and parallel token lists reaches it, and lets errors say exactly what was
expected.

On a syntax error the parser records it, skips to the end of the statement
(the next `;` at its level) and goes on, so one run reports every error.

Grammar decisions where DESIGN.md §2 is silent:
- The parts of a point `<x, y, z>` are additive expressions: a comparison or
  logical operator inside a point must be parenthesised (`<(a > b), 0, 0>`),
  since a bare `>` ends the point.
- After `at`, `frame` followed by the start of an expression is a frame cue
  (`at frame 12`); otherwise `frame` is the pseudo-variable (`at frame sec`).
- Between cues, `name(...)` is an interpolation function with arguments unless
  the parenthesis is followed by `at` or a binary operator other than `-`, in
  which case it was the cue's value: `ease (x) at 2 sec` eases to the value
  `x`, while `tcb(0, 0, 1) -1 at 2 sec` goes to -1 with those arguments.
- A unary minus applied directly to a number is folded into the number
  (`-2` is the number -2), except as the base of `^`: `-2^2` is -(2^2).
"""

from __future__ import annotations

from ..errors import MAX_ERRORS, CharliErrors, CharliSyntaxError, ErrorList, Source
from . import syntax as S
from ..scene import expr as E
import re

from .lexer import EOF, NAME, NUMBER, STATEMENT, STRING, Tokens, tokenize, unquote

MAX_NESTING = 100  # deeper nesting of expressions or blocks is refused, never a RecursionError
_INF = float("inf")

_BINARY_PREC = {
    "|": 1, "&": 2, "=": 3, "eq": 3, "neq": 3,
    "<": 4, ">": 4, "leq": 4, "geq": 4,
    "+": 5, "-": 5, "*": 6, "/": 6, "%": 6,
}
_POINT_PREC = 5  # the parts of a point are additive expressions
_EXPR_START = frozenset({NUMBER, NAME, STRING, "(", "-", "!", "<", "{", "time", "frame", "limit"})
_OPERATORS = frozenset(_BINARY_PREC) | {"^"}
_ARG_END = frozenset({",", ")"})
# one call of a plain statement (a STATEMENT token): its name, and its arguments' text when it has them
_PLAIN_CALL = re.compile(r"[ \t\r\n\f]*([A-Za-z_][A-Za-z0-9_]*)(?:[ \t\r\n\f]*\(([^)]*)\))?")


class _TooLarge(Exception):
    """A plain statement holds a number too large to be one: it is read token by token, which says so."""

_DESCRIBE = {NAME: "a name", NUMBER: "a number", STRING: "a string", EOF: "the end of the file"}


def describe(kind: str, text: str) -> str:
    if kind in (NAME, NUMBER):
        return f"`{text}`"
    if kind == STATEMENT:  # (what its first token is)
        return f"`{_PLAIN_CALL.match(text).group(1)}`"
    return _DESCRIBE.get(kind, f"`{text}`")


class Bail(Exception):
    """Abandons the current statement after its error has been recorded."""


class Parser:
    """One parse of one source; use `parse()`."""

    def __init__(self, tokens: Tokens, errors: list) -> None:
        self.source: Source = tokens.source
        self.kinds = tokens.kinds
        self.texts = tokens.texts
        self.starts = tokens.starts
        self.comments = tokens.comments
        self.ci = 0  # next comment not yet attached
        self.i = 0
        self.depth = 0
        self.errors = errors
        self.values: dict[str, float] = {}     # number text -> its value: one float a distinct number
        self.negated: dict[float, float] = {}  # value -> its negation, likewise
        self.names: dict[str, str] = {}        # one string object a distinct name, for the whole tree

    # -------------------------------------------------------------------- helpers
    def end_of(self, i: int) -> int:
        return self.starts[i] + len(self.texts[i])

    def error(self, message: str, i: int | None = None, hint: str | None = None) -> Bail:
        i = self.i if i is None else i
        if self.kinds[i] == STATEMENT:
            self.expand(i)
        start = self.starts[i]
        end = start + max(1, len(self.texts[i]))
        self.errors.append(CharliSyntaxError(message, self.source, start, end, hint=hint))  # (capped)
        if len(self.errors) > MAX_ERRORS:  # (an ErrorList stops at its cap; a plain list stops here)
            raise CharliErrors(list(self.errors[:MAX_ERRORS]), stopped=True)
        return Bail()

    def expect(self, kind: str, what: str) -> int:
        i = self.i
        if self.kinds[i] != kind:
            raise self.error(f"expected {what}, found {describe(self.kinds[i], self.texts[i])}")
        self.i = i + 1
        return i

    def nest(self) -> None:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.error(f"nested more than {MAX_NESTING} levels deep")

    def leading(self, pos: int) -> list[str]:
        """The comments before offset `pos` not yet attached to anything."""
        comments, ci = self.comments, self.ci
        if ci >= len(comments) or comments[ci].start >= pos:
            return []
        out = []
        while ci < len(comments) and comments[ci].start < pos:
            out.append(comments[ci].text)
            ci += 1
        self.ci = ci
        return out

    def trailing(self, after: int) -> str | None:
        """A comment on the same line right after offset `after`, before the next token."""
        ci = self.ci
        if ci < len(self.comments):
            c = self.comments[ci]
            base = self.source.base  # (offsets of an included file start at its base)
            if c.start < self.starts[self.i] and "\n" not in self.source.text[after - base:c.start - base] \
                    and "\n" not in c.text:
                self.ci = ci + 1
                return c.text
        return None

    def synchronize(self) -> None:
        """Skip to just past the next `;` at this level (or stop before `end`/`else`/EOF)."""
        kinds = self.kinds
        depth = 0
        while True:
            k = kinds[self.i]
            if k == EOF:
                return
            if k == STATEMENT:  # (a whole statement, its `;` included)
                self.i += 1
                if depth == 0:
                    return
                continue
            if k in ("(", "{"):
                depth += 1
            elif k in (")", "}"):
                depth = max(0, depth - 1)
            elif depth == 0 and k == ";":
                self.i += 1
                return
            elif depth == 0 and k in ("end", "else", "def", "var", "control", "include"):
                return
            self.i += 1

    # -------------------------------------------------------------------- bodies
    def script(self) -> S.Script:
        return S.Script(self.body(in_def=None))

    def body(self, in_def: S.Definition | None, def_token: int = 0) -> S.Body:
        """`{var_decl} {definition} {statement ";"}`, up to `limit`/`end` (or EOF at the top)."""
        body = S.Body()
        kinds = self.kinds
        while True:
            k = kinds[self.i]
            if k == EOF:
                if in_def is not None:
                    self.error(f"`def {in_def.name}` has no `end`", def_token,
                               hint="close the definition with `end;`")
                break
            if in_def is None and k in ("end", "limit", "else"):
                if k == "limit":
                    self.error("`limit` sets the recursion limit of a definition: it can only stand "
                               "just before the definition's `end`")
                else:
                    self.error(f"unexpected `{k}`: nothing is open here")
                self.i += 1
                self.synchronize()
                continue
            if k == "end" or k == "limit":
                break
            try:
                if k == "var":
                    if body.defs or body.stmts:
                        self.error("`var` declarations come first in a body, before definitions "
                                   "and statements")
                    if body.controls:
                        self.error("`var` declarations come before `control` declarations")
                    body.vars.append(self.var_decl())
                elif k == "control":
                    if in_def is not None:
                        self.error("`control` declarations belong at the top of the script, not "
                                   "inside a definition")
                    elif body.defs or body.stmts:
                        self.error("`control` declarations come after the `var` declarations of "
                                   "the script, before definitions and statements")
                    body.controls.append(self.control_decl())
                elif k == "include":
                    body.includes.append(self.include(body))
                elif k == "def":
                    if body.stmts:
                        self.error("definitions come before the statements of a body")
                    body.defs.append(self.definition())
                else:
                    body.stmts.append(self.statement_semi())
            except Bail:
                self.synchronize()
        body.end_comments = self.leading(self.starts[self.i])
        return body

    def include(self, body: S.Body) -> S.IncludeStmt:
        """`include "path";`, placed after what the body holds so far."""
        start_i = self.i
        leading = self.leading(self.starts[start_i])
        self.i += 1
        path_i = self.expect(STRING, 'the file to include, as a string: include "shapes.charli";')
        semi = self.expect(";", "`;` after the include")
        if body.stmts:
            where = ("stmts", len(body.stmts))
        elif body.defs:
            where = ("defs", len(body.defs))
        else:
            where = ("head", len(body.vars))
        inc = S.IncludeStmt(unquote(self.texts[path_i]), *where, S.Comments(leading), self.starts[start_i],
                            self.end_of(path_i))
        inc.comments.leading += self.leading(self.starts[semi])
        inc.comments.trailing = self.trailing(self.end_of(semi))
        return inc

    def var_decl(self) -> S.VarDecl:
        start_i = self.i
        leading = self.leading(self.starts[start_i])
        self.i += 1
        name_i = self.expect(NAME, "a variable name after `var`")
        init = None
        if self.kinds[self.i] == "=":
            self.i += 1
            init = self.expr()
        semi = self.expect(";", "`;` after the variable declaration")
        decl = S.VarDecl(self.texts[name_i], init, S.Comments(leading), self.starts[name_i],
                         self.end_of(name_i))
        decl.comments.leading += self.leading(self.starts[semi])
        decl.comments.trailing = self.trailing(self.end_of(semi))
        return decl

    def control_decl(self) -> S.ControlDecl:
        """`control name = kind(args);`."""
        start_i = self.i
        leading = self.leading(self.starts[start_i])
        self.i += 1
        name_i = self.expect(NAME, "a controller name after `control`")
        self.expect("=", "`=` and the kind of controller, as in `control sparks = particles(...)`")
        kind_i = self.expect(NAME, "the kind of controller, as in `particles(...)`")
        args = self.args() if self.kinds[self.i] == "(" else []
        semi = self.expect(";", "`;` after the controller declaration")
        decl = S.ControlDecl(self.texts[name_i], self.texts[kind_i], args, S.Comments(leading),
                             self.starts[name_i], self.end_of(name_i), self.starts[kind_i])
        decl.comments.leading += self.leading(self.starts[semi])
        decl.comments.trailing = self.trailing(self.end_of(semi))
        return decl

    def definition(self) -> S.Definition:
        def_i = self.i
        leading = self.leading(self.starts[def_i])
        self.i += 1
        name_i = self.expect(NAME, "a model name after `def`")
        params: list[str] = []
        param_starts: list[int] = []
        if self.kinds[self.i] == "(":
            self.i += 1
            if self.kinds[self.i] != ")":
                while True:
                    p = self.expect(NAME, "a parameter name")
                    params.append(self.texts[p])
                    param_starts.append(self.starts[p])
                    if self.kinds[self.i] != ",":
                        break
                    self.i += 1
            self.expect(")", "`)` or `,` in the parameter list")
        d = S.Definition(self.texts[name_i], params, S.Body(), None, S.Comments(leading),
                         self.starts[def_i], self.end_of(name_i), self.starts[name_i], param_starts)
        self.nest()
        d.body = self.body(in_def=d, def_token=def_i)
        self.depth -= 1
        if self.kinds[self.i] == "limit":
            self.i += 1
            try:
                d.limit = self.expr()
                self.expect(";", "`;` after the limit")
            except Bail:
                self.synchronize()
            d.body.end_comments += self.leading(self.starts[self.i])
        if self.kinds[self.i] == EOF:  # reported by body()
            raise Bail()
        if self.kinds[self.i] != "end":
            raise self.error(f"expected `end` to close `def {d.name}`, found "
                             f"{describe(self.kinds[self.i], self.texts[self.i])}")
        self.i += 1
        semi = self.expect(";", "`;` after `end`")
        d.comments.trailing = self.trailing(self.end_of(semi))
        return d

    def block(self, stops: tuple[str, ...]) -> tuple[list[S.Stmt], list[str]]:
        """Statements up to one of `stops` (the `end` or `else` of an `if` or `for`)."""
        stmts: list[S.Stmt] = []
        kinds = self.kinds
        self.nest()
        while kinds[self.i] not in stops:
            k = kinds[self.i]
            if k == EOF:
                raise self.error("this block has no `end`", hint="close `if` and `for` with `end;`")
            if k in ("def", "var", "limit", "include"):
                self.error(f"`{k}` cannot stand inside `if` or `for`; "
                           + ("include the file in the enclosing definition" if k == "include" else
                              "declare it in the enclosing definition"))
                try:  # read it whole, so that its own `end` does not close this block
                    if k == "def":
                        self.definition()
                    elif k == "var":
                        self.var_decl()
                    else:
                        self.i += 1
                        self.synchronize()
                except Bail:
                    self.synchronize()
                continue
            try:
                stmts.append(self.statement_semi())
            except Bail:
                self.synchronize()
        self.depth -= 1
        return stmts, self.leading(self.starts[self.i])

    # -------------------------------------------------------------------- statements
    def statement_semi(self) -> S.Stmt:
        i = self.i
        if self.kinds[i] == STATEMENT:
            try:
                stmt = self.plain(i)
            except _TooLarge:
                self.expand(i)
                return self.statement_semi()
            self.i = i + 1
            if self.ci < len(self.comments):
                stmt.comments.leading = self.leading(self.starts[i])
                stmt.comments.trailing = self.trailing(self.starts[i] + len(self.texts[i]))
            return stmt
        if self.ci >= len(self.comments):  # no comment left to attach (most statements of a big script)
            if self.kinds[i] == NAME and self.kinds[i + 1] != "=":
                stmt = self.call_stmt()
            else:
                stmt = self.statement()
            if self.kinds[self.i] != ";":
                self.expect(";", "`;` after the statement")
            self.i += 1
            return stmt
        leading = self.leading(self.starts[i])
        stmt = self.statement()
        stmt.comments.leading = leading
        semi = self.expect(";", "`;` after the statement")
        stmt.comments.leading += self.leading(self.starts[semi])
        stmt.comments.trailing = self.trailing(self.end_of(semi))
        return stmt

    def statement(self) -> S.Stmt:
        k = self.kinds[self.i]
        start = self.starts[self.i]
        if k == NAME:
            if self.kinds[self.i + 1] == "=":
                name_i = self.i
                self.i += 2
                value = self.expr()
                return S.AssignStmt(self.texts[name_i], value, S.Comments(), start,
                                    self.end_of(self.i - 1), self.end_of(name_i))
            return self.call_stmt()
        if k == "if":
            self.i += 1
            cond = self.expr()
            then, end_comments = self.block(("else", "end"))
            orelse = None
            if self.kinds[self.i] == "else":
                self.i += 1
                then_end = end_comments
                orelse, end_comments = self.block(("end",))
                end_comments = then_end + end_comments
            self.i += 1  # end
            return S.IfStmt(cond, then, orelse, S.Comments(), end_comments, start, self.end_of(self.i - 1))
        if k == "for":
            self.i += 1
            var_i = self.expect(NAME, "a loop variable after `for`")
            self.expect("=", "`=` after the loop variable")
            first = self.expr()
            self.expect("to", "`to` between the loop's bounds")
            last = self.expr()
            body, end_comments = self.block(("end",))
            self.i += 1
            return S.ForStmt(self.texts[var_i], first, last, body, S.Comments(), end_comments, start,
                             self.end_of(self.i - 1), self.end_of(var_i))
        if k == "prototype":
            self.i += 1
            if self.kinds[self.i] != NAME:
                raise self.error("expected a primitive after `prototype`")
            inner = self.call_stmt()
            return S.PrototypeStmt(inner, S.Comments(), start, inner.end)
        if k in ("time", "frame", "limit"):
            raise self.error(f"`{k}` is a pseudo-variable: it cannot be assigned or instanced")
        raise self.error(f"expected a statement, found {describe(k, self.texts[self.i])}")

    def plain(self, i: int) -> S.CallStmt:
        """The statement of a STATEMENT token: calls whose arguments are numbers (see the lexer), read
        from its text, with what reading it token by token would give."""
        text = self.texts[i]
        base = self.starts[i]
        names, values, Number = self.names, self.values, E.Number
        match = _PLAIN_CALL.match
        calls = []
        pos = 0
        while True:
            m = match(text, pos)
            if m is None:
                break
            name = m.group(1)
            name = names.setdefault(name, name)
            at = base + m.start(1)
            inside = m.group(2)
            pos = m.end()
            if inside is None:
                calls.append(S.Call(name, None, at, at + len(name)))
                continue
            args = []
            if inside and not inside.isspace():
                p = base + m.start(2)
                for piece in inside.split(","):
                    num = piece.strip()
                    start = p + piece.index(num[0])
                    p += len(piece) + 1
                    if num[0] == "-":
                        digits = num[1:].lstrip()
                        value = values.get(digits)
                        if value is None:
                            value = self.value_of(digits)
                        value = self.negate(value)
                    else:
                        value = values.get(num)
                        if value is None:
                            value = self.value_of(num)
                    args.append(Number(value, start, start + len(num)))
            calls.append(S.Call(name, args, at, base + pos))
        head = calls[0]
        return S.CallStmt(head, calls[1:], None, S.Comments(), head.start, calls[-1].end)

    def value_of(self, text: str) -> float:
        value = float(text)
        if value == _INF:
            raise _TooLarge
        self.values[text] = value
        return value

    def expand(self, i: int) -> None:
        """Put the tokens of STATEMENT token `i` in its place (to report an error at one of them)."""
        start = self.starts[i]
        tokens = tokenize(self.source, None, start, start + len(self.texts[i]), plain=False)
        self.kinds[i:i + 1] = tokens.kinds[:-1]
        self.texts[i:i + 1] = tokens.texts[:-1]
        self.starts[i:i + 1] = tokens.starts[:-1]

    def call(self) -> S.Call:
        i = self.i
        if self.kinds[i] != NAME:
            self.expect(NAME, "a name")
        self.i = i + 1
        text = self.texts[i]
        name = self.names.setdefault(text, text)
        start = self.starts[i]
        if self.kinds[i + 1] != "(":
            return S.Call(name, None, start, start + len(text))
        args = self.args()
        j = self.i - 1
        return S.Call(name, args, start, self.starts[j] + len(self.texts[j]))

    def call_stmt(self) -> S.CallStmt:
        start = self.starts[self.i]
        head = self.call()
        modifiers = []
        kinds = self.kinds
        while kinds[self.i] == NAME:
            modifiers.append(self.call())
        cast = self.cast() if kinds[self.i] == "cast" else None
        if kinds[self.i] not in (";",):
            raise self.error(f"expected `;` after the statement, found "
                             f"{describe(kinds[self.i], self.texts[self.i])}",
                             hint="a statement is `name(args)` followed by transforms, attributes "
                                  "or operations, and ends with `;`")
        return S.CallStmt(head, modifiers, cast, S.Comments(), start, self.end_of(self.i - 1))

    def cast(self) -> S.CastSpec:
        start = self.starts[self.i]
        self.i += 1
        self.expect("to", "`to` after `cast`")
        target = self.expect(NAME, "a primitive type after `cast to`")
        modifiers = []
        while self.kinds[self.i] == NAME:
            modifiers.append(self.call())
        nxt = self.cast() if self.kinds[self.i] == "cast" else None
        return S.CastSpec(self.texts[target], modifiers, nxt, start, self.end_of(self.i - 1))

    def args(self) -> list[E.Expr]:
        kinds = self.kinds
        i = self.i + 1  # (
        out: list[E.Expr] = []
        if kinds[i] != ")":
            ends = _ARG_END
            while True:
                k = kinds[i]
                if k == NUMBER and kinds[i + 1] in ends:  # a number, the commonest argument
                    out.append(self.number(i))
                    i += 1
                elif k == "-" and kinds[i + 1] == NUMBER and kinds[i + 2] in ends:  # a negative one
                    n = self.number(i + 1)
                    n.value = self.negate(n.value)
                    n.start = self.starts[i]
                    n.end = self.starts[i + 1] + len(self.texts[i + 1])
                    out.append(n)
                    i += 2
                else:
                    self.i = i
                    out.append(self.expr())
                    i = self.i
                if kinds[i] != ",":
                    break
                i += 1
        self.i = i
        if kinds[i] != ")":
            self.expect(")", "`)` or `,` in the argument list")
        self.i = i + 1
        return out

    # -------------------------------------------------------------------- expressions
    def number(self, i: int) -> E.Number:
        text = self.texts[i]
        start = self.starts[i]
        value = self.values.get(text)
        if value is None:
            value = float(text)
            if value == _INF:
                self.error(f"the number {text} is too large", i)
            else:
                self.values[text] = value
        return E.Number(value, start, start + len(text))

    def known(self, i: int) -> bool:
        """Whether number token `i` has a value (it has, unless it is too large: `number` reports it)."""
        text = self.texts[i]
        if text in self.values:
            return True
        value = float(text)
        if value == _INF:
            return False
        self.values[text] = value
        return True

    def negate(self, value: float) -> float:
        """-value, one float for each distinct value negated (zero keeps its own: -0.0 is not 0.0)."""
        if value == 0.0:   # (0.0 and -0.0 are one key)
            return -value
        neg = self.negated.get(value)
        if neg is None:
            neg = self.negated[value] = -value
        return neg

    def expr(self, min_prec: int = 1) -> E.Expr:
        kinds = self.kinds
        i = self.i
        # fast path: a lone number (the commonest expression in baked captures)
        if kinds[i] == NUMBER and kinds[i + 1] not in _OPERATORS:
            self.i = i + 1
            return self.number(i)
        left = self.unary()
        prec_of = _BINARY_PREC
        while True:
            op = kinds[self.i]
            prec = prec_of.get(op)
            if prec is None or prec < min_prec:
                return left
            self.i += 1
            right = self.expr(prec + 1)
            left = E.Binary("=" if op == "eq" else op, left, right, left.start, right.end)

    def unary(self) -> E.Expr:
        k = self.kinds[self.i]
        if k == "-" or k == "!":
            start = self.starts[self.i]
            self.i += 1
            self.nest()
            operand = self.unary()
            self.depth -= 1
            if k == "-" and type(operand) is E.Number:
                return E.Number(self.negate(operand.value), start, operand.end)
            return E.Unary(k, operand, start, operand.end)
        base = self.primary()
        if self.kinds[self.i] == "^":
            self.i += 1
            self.nest()
            exponent = self.unary()
            self.depth -= 1
            return E.Binary("^", base, exponent, base.start, exponent.end)
        return base

    def primary(self) -> E.Expr:
        i = self.i
        k = self.kinds[i]
        text = self.texts[i]
        start = self.starts[i]
        if k == NUMBER:
            self.i = i + 1
            return self.number(i)
        if k == NAME:
            self.i = i + 1
            if self.kinds[i + 1] == "(":
                self.nest()
                args = self.args()
                self.depth -= 1
                return E.CallExpr(text, args, start, self.end_of(self.i - 1))
            if self.kinds[i + 1] == ".":
                return self.channel(text, start)
            return E.Name(text, start, start + len(text))
        if k == STRING:
            self.i = i + 1
            return E.String(unquote(text), start, start + len(text))
        if k in ("time", "frame", "limit"):
            self.i = i + 1
            return E.Pseudo(k, start, start + len(text))
        if k == "(":
            self.i = i + 1
            self.nest()
            inner = self.expr()
            self.depth -= 1
            self.expect(")", "`)` to close the parenthesis")
            return inner
        if k == "<":
            return self.point()
        if k == "{":
            return self.interp()
        raise self.error(f"expected an expression, found {describe(k, text)}")

    def channel(self, controller: str, start: int) -> E.ChannelRef:
        """`controller.channel` or `controller.channel[index]` (the controller's name is read)."""
        self.i += 1  # the `.`
        ch_i = self.expect(NAME, f"the name of a channel of `{controller}` after `.`")
        index = None
        end = self.end_of(ch_i)
        if self.kinds[self.i] == "[":
            self.i += 1
            self.nest()
            index = self.expr()
            self.depth -= 1
            end = self.end_of(self.expect("]", "`]` to close the index"))
        return E.ChannelRef(controller, self.texts[ch_i], index, start, end)

    def point(self) -> E.Point:
        start = self.starts[self.i]
        self.i += 1
        self.nest()
        x = self.expr(_POINT_PREC)
        self.expect(",", "`,` between the parts of a point")
        y = self.expr(_POINT_PREC)
        self.expect(",", "`,` between the parts of a point")
        z = self.expr(_POINT_PREC)
        self.depth -= 1
        if self.kinds[self.i] != ">":
            hint = ("a comparison inside a point needs parentheses: <(a > b), 0, 0>"
                    if self.kinds[self.i] in _BINARY_PREC else None)
            raise self.error(f"expected `>` to close the point, found "
                             f"{describe(self.kinds[self.i], self.texts[self.i])}", hint=hint)
        self.i += 1
        return E.Point(x, y, z, start, self.end_of(self.i - 1))

    def interp(self) -> E.Interp:
        start = self.starts[self.i]
        self.i += 1
        self.nest()
        cues = [self.cue()]
        fns: list[E.FnSpec] = []
        kinds, texts, starts = self.kinds, self.texts, self.starts
        values, names, operators = self.values, self.names, _OPERATORS
        Number, Cue, FnSpec = E.Number, E.Cue, E.FnSpec
        while kinds[self.i] != "}":
            i = self.i
            if kinds[i] == NAME and kinds[i + 1] != "(":
                # the cue of a baked track, read here whole: `fn [-]number at frame number` or
                # `fn [-]number at number sec`
                j = i + 2 if kinds[i + 1] == "-" else i + 1
                if kinds[j] == NUMBER and kinds[j + 1] == "at":
                    if kinds[j + 2] == "frame" and kinds[j + 3] == NUMBER and kinds[j + 4] not in operators:
                        t, after, unit = j + 3, j + 4, "frame"
                    elif kinds[j + 2] == NUMBER and kinds[j + 3] == "sec":
                        t, after, unit = j + 2, j + 4, "sec"
                    else:
                        t = 0
                    if t and self.known(j) and self.known(t):
                        text = texts[i]
                        at = starts[i]
                        fns.append(FnSpec(names.setdefault(text, text), [], at, at + len(text)))
                        text = texts[j]
                        at = starts[j]
                        value = values[text]
                        if j != i + 1:
                            value = self.negate(value)
                            v = Number(value, starts[i + 1], at + len(text))
                        else:
                            v = Number(value, at, at + len(text))
                        text = texts[t]
                        at = starts[t]
                        end = after - 1
                        cues.append(Cue(v, Number(values[text], at, at + len(text)), unit, v.start,
                                        starts[end] + len(texts[end])))
                        self.i = after
                        continue
            if kinds[self.i] != NAME:
                raise self.error(f"expected an interpolation function (such as `linear`) or `}}`, found "
                                 f"{describe(kinds[self.i], self.texts[self.i])}")
            fns.append(self.fn_spec())
            cues.append(self.cue())
        self.depth -= 1
        if len(cues) < 2:
            raise self.error("an interpolation needs at least two cues", self.i,
                             hint="write { 0 at 0 sec linear 1 at 2 sec }")
        self.i += 1
        return E.Interp(cues, fns, start, self.end_of(self.i - 1))

    def fn_spec(self) -> E.FnSpec:
        i = self.i
        self.i += 1
        text = self.texts[i]
        name = self.names.setdefault(text, text)
        args: list[E.Expr] = []
        if self.kinds[self.i] != "(":
            start = self.starts[i]
            return E.FnSpec(name, args, start, start + len(text))
        if self.kinds[self.i] == "(":
            save = self.i
            saved_errors = len(self.errors)
            try:
                args = self.args()
                follows = self.kinds[self.i]
            except Bail:
                follows = "at"
            if follows == "at" or (follows in _OPERATORS and follows != "-"):  # it was the cue's value
                del self.errors[saved_errors:]
                self.i = save
                args = []
        return E.FnSpec(name, args, self.starts[i], self.end_of(self.i - 1))

    def cue(self) -> E.Cue:
        kinds = self.kinds
        i = self.i
        if kinds[i] == NUMBER and kinds[i + 1] == "at":  # fast paths: a number, as baked cues are
            value: E.Expr = self.number(i)
            i += 2
        elif kinds[i] == "-" and kinds[i + 1] == NUMBER and kinds[i + 2] == "at":
            value = self.number(i + 1)
            value.value = self.negate(value.value)
            value.start = self.starts[i]
            value.end = self.starts[i + 1] + len(self.texts[i + 1])
            i += 3
        else:
            value = self.expr()
            self.expect("at", "`at` and a time after the cue's value")
            i = self.i
        k = kinds[i]
        if k == "frame" and kinds[i + 1] in _EXPR_START:
            if kinds[i + 1] == NUMBER and kinds[i + 2] not in _OPERATORS:
                time = self.number(i + 1)
                self.i = i + 2
            else:
                self.i = i + 1
                time = self.expr()
            unit = "frame"
        else:
            if k == NUMBER and kinds[i + 1] == "sec":
                time = self.number(i)
                self.i = i + 2
            else:
                self.i = i
                time = self.expr()
                self.expect("sec", "`sec` after the cue's time (or write `at frame N`)")
            unit = "sec"
        j = self.i - 1
        return E.Cue(value, time, unit, value.start, self.starts[j] + len(self.texts[j]))


def parse(source: Source, errors: list | None = None) -> S.Script:
    """Parse a whole script. Errors go into `errors` (an `ErrorList`, which stops the parse at its
    cap) when given; else they are raised together."""
    collect = ErrorList() if errors is None else errors
    tokens = tokenize(source, collect)
    tree = Parser(tokens, collect).script()
    if errors is None and collect:
        raise CharliErrors(collect)
    return tree
