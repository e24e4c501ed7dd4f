"""Resolver: a syntax tree and a registry in, a scene description out.

Decides what every name is — model, variable, parameter, loop variable,
primitive, transform, attribute, operation, interpolation function or builtin
— under nested lexical scoping (DESIGN.md §2): a definition sees its own
parameters, variables and nested definitions, then those of the definitions
around it, then the script's. A definition is visible throughout the body
that declares it (so siblings may refer to each other in any order); a
variable from its declaration on. User names shadow shipped ones: the thesis's
cube script defines its own `cube`.

Arguments to shipped types are checked against their signatures here, so a
wrong count or an evidently wrong kind (a string where a number goes) is an
error at load with its position. Every error is collected; resolution goes on
so one run reports them all.
"""

from __future__ import annotations

from ..errors import CharliArityError, CharliError, CharliErrors, CharliNameError, ErrorList, Source, did_you_mean
from ..scene import description as D
from ..scene import expr as E
from ..scene.expr import (ControllerTrack, InterpFn, InterpolatorTrack, fmt_number, kind_of, quote, walk_expr,
                          write_expr)
from ..types.base import Param, arity
from . import syntax as S
from .include import expand
from .lexer import tokenize
from .parser import Parser, Bail

_CATEGORY_NOUN = {"primitive": "a primitive", "transform": "a transform", "attribute": "an attribute",
                  "operation": "an operation"}


class Scope:
    """One level of names: a node's (parameters, variables, definitions) or a `for` body's."""

    __slots__ = ("names", "parent", "node")

    def __init__(self, parent: "Scope | None", node: D.Node) -> None:
        self.names: dict[str, object] = {}
        self.parent = parent
        self.node = node

    def lookup(self, name: str):
        scope: Scope | None = self
        while scope is not None:
            found = scope.names.get(name)
            if found is not None:
                return found
            scope = scope.parent
        return None

    def visible(self) -> list[str]:
        out: list[str] = []
        scope: Scope | None = self
        while scope is not None:
            out.extend(scope.names)
            scope = scope.parent
        return out


def signature_text(params: tuple[Param, ...]) -> str:
    parts = []
    for p in params:
        if p.variadic:
            parts.append(f"{p.name}...")
        elif not p.required:
            default = p.default
            text = (fmt_number(float(default)) if isinstance(default, (int, float)) else
                    quote(default) if isinstance(default, str) else repr(default))
            parts.append(f"{p.name}={text}")
        else:
            parts.append(p.name)
    return ", ".join(parts)


def _count(n: int) -> str:
    return f"{n} argument" + ("" if n == 1 else "s")


class Resolver:
    """One resolution of one syntax tree; use `resolve()`."""

    def __init__(self, source: Source, registry, errors: list[CharliError], consume: bool = False,
                 includer=None) -> None:
        self.source = source
        self.registry = registry
        self.errors = errors
        self.consume = consume
        self.includer = includer
        self.found_files: dict[int, str] = {}  # id of an include statement -> the file it named
        self.model_uses: list[tuple[D.Instance | E.ModelValue, D.Node]] = []
        self.signatures: dict = {}  # type -> (fewest, most, whether any number fits every parameter)
        self.plain_fns: dict[str, InterpFn] = {}  # interpolation functions used without arguments

    def error(self, cls, message: str, start: int, end: int, hint: str | None = None) -> None:
        self.errors.append(cls(message, self.source, start, end, hint=hint))

    # -------------------------------------------------------------------- structure
    def resolve(self, script: S.Script) -> D.Description:
        root = D.Node(None, start=0, end=len(self.source.text))
        self.body(root, script.body, Scope(None, root))
        self.check_model_arguments()
        return D.Description(root, self.source)

    def body(self, node: D.Node, body: S.Body, scope: Scope) -> None:
        node.end_comments = list(body.end_comments)
        if body.includes:
            body = self.expand(node, body)
        children: list[tuple[D.Node, S.Definition]] = []
        for d in body.defs:  # every definition of a body is visible throughout it
            child = D.Node(d.name, node, comments=d.comments, start=d.start, end=d.end)
            if self.declare(scope, d.name, child, d.name_start, d.name_start + len(d.name)):
                node.definitions.append(child)
                children.append((child, d))
        for v in body.vars:
            init = self.expr(v.init, scope) if v.init is not None else None
            var = D.Variable(v.name, init, node, v.comments, v.start, v.end)
            if self.declare(scope, v.name, var, v.start, v.end):
                node.variables.append(var)
        for c in body.controls:
            control = self.control(c, scope)
            if control is not None and self.declare(scope, c.name, control, c.start, c.end):
                node.controls.append(control)
        for child, d in children:
            inner = Scope(scope, child)
            for i, pname in enumerate(d.params):
                pstart = d.param_starts[i] if i < len(d.param_starts) else d.start
                param = D.Parameter(pname, i, child, pstart, pstart + len(pname))
                if self.declare(inner, pname, param, pstart, pstart + len(pname)):
                    child.params.append(param)
            self.body(child, d.body, inner)
            if d.limit is not None:
                child.limit = self.limit_expr(d.limit, inner)
        node.items = self.stmts(body.stmts, scope, top=node.parent is None)
        protos = [it for it in node.items if isinstance(it, D.Prototype)]
        for extra in protos[1:]:
            self.error(CharliNameError, f"`{node.name}` already has a prototype", extra.start, extra.end)
        if protos and node.parent is None:
            self.error(CharliNameError, "a prototype stands in for a model: write it inside a definition",
                       protos[0].start, protos[0].end)

    # -------------------------------------------------------------------- include
    def expand(self, node: D.Node, body: S.Body) -> S.Body:
        """The body with the files it includes placed where the `include`s stand
        (`charli.lang.include.expand`)."""
        return expand(self, node, body)

    def declare(self, scope: Scope, name: str, binding, start: int, end: int) -> bool:
        if name in scope.names:
            prior = scope.names[name]
            what = {D.Node: "a model", D.Variable: "a variable", D.Parameter: "a parameter",
                    D.Control: "a controller"}.get(type(prior), "a name")
            self.error(CharliNameError, f"`{name}` is already declared here as {what}", start, end)
            return False
        scope.names[name] = binding
        return True

    def stmts(self, stmts: list[S.Stmt], scope: Scope, top: bool = False) -> list[D.Item]:
        items = []
        consume = self.consume
        for i, st in enumerate(stmts):
            if consume:  # (the statement's own nodes freed as the next is resolved: see `resolve`)
                stmts[i] = None
            item = self.stmt(st, scope)
            if item is not None:
                items.append(item)
        return items

    def stmt(self, st: S.Stmt, scope: Scope) -> D.Item | None:
        t = type(st)
        if t is S.CallStmt:
            return self.call_stmt(st, scope)
        if t is S.AssignStmt:
            target = scope.lookup(st.name)
            value = self.expr(st.value, scope)
            if type(target) is D.Variable:
                return D.Assign(st.name, target, value, st.comments, st.start, st.end)
            if target is None:
                self.unknown(st.name, st.start, st.name_end, scope, "variable",
                             extra=" (declare it with `var`)")
            else:
                self.error(CharliNameError, f"cannot assign to {self.describe(target)} `{st.name}`: only "
                           "variables declared with `var` can be assigned", st.start, st.name_end)
            return None
        if t is S.IfStmt:
            cond = self.expr(st.condition, scope)
            then = self.stmts(st.then, scope)
            orelse = self.stmts(st.orelse, scope) if st.orelse is not None else None
            return D.If(cond, then, orelse, st.comments, list(st.end_comments), st.start, st.end)
        if t is S.ForStmt:
            first = self.expr(st.first, scope)
            last = self.expr(st.last, scope)
            inner = Scope(scope, scope.node)
            var = D.LoopVar(st.var, st.start, st.var_end)
            inner.names[st.var] = var
            body = self.stmts(st.body, inner)
            return D.For(var, st.var, first, last, body, st.comments, list(st.end_comments),
                         st.start, st.end)
        if t is S.PrototypeStmt:
            inner = self.call_stmt(st.stmt, scope)
            if inner is None:
                return None
            if not isinstance(inner, D.PrimitiveItem):
                self.error(CharliNameError, "a prototype is a primitive (such as `cube(1)`), "
                           f"not `{st.stmt.head.name}`", st.stmt.head.start, st.stmt.head.end)
                return None
            inner.comments = D.Comments()
            return D.Prototype(inner, st.comments, st.start, st.end)
        raise TypeError(f"unknown statement {st!r}")  # a bug in the parser, not user input

    def call_stmt(self, st: S.CallStmt, scope: Scope) -> D.Item | None:
        head = st.head
        name = head.name
        binding = scope.lookup(name)
        args = self.args(head.args, scope)
        modifiers = self.modifiers(st.modifiers, scope)
        cast = self.cast(st.cast, scope) if st.cast is not None else None
        if type(binding) is D.Node:
            self.check_model_arity(binding, args, head.start, head.end)
            inst = D.Instance(name, binding, args, modifiers, cast, st.comments, st.start, st.end)
            self.model_uses.append((inst, binding))
            self.check_operations(modifiers, None, name)
            return inst
        if type(binding) is D.Parameter:
            if head.args is not None:
                self.error(CharliArityError, f"parameter `{name}` holds a model together with its arguments: "
                           f"write `{name}` without arguments", head.start, head.end)
            binding.as_model = True
            self.check_operations(modifiers, None, name)
            return D.Instance(name, binding, None, modifiers, cast, st.comments, st.start, st.end)
        if binding is not None:
            self.error(CharliNameError, f"`{name}` is {self.describe(binding)}: it cannot be instanced",
                       head.start, head.end)
            return None
        stype = self.registry.statement_type(name)
        if stype is None:
            if name in self.registry.builtins:
                self.error(CharliNameError, f"`{name}` is a function: it gives a value, so it cannot "
                           "stand as a statement", head.start, head.end)
            else:
                self.unknown(name, head.start, head.start + len(name), scope, "model or primitive")
            return None
        self.check_args(stype, name, args, head.start, head.end)
        cat = stype.category
        if cat == "primitive":
            self.check_operations(modifiers, stype, name)
            return D.PrimitiveItem(name, stype, args, modifiers, cast, st.comments, st.start, st.end)
        if st.modifiers or st.cast is not None:
            bad = st.modifiers[0] if st.modifiers else st.cast
            self.error(CharliNameError, f"a bare {cat} statement takes nothing after it: write "
                       f"`{name}(...);` on its own, or put it after the statement it applies to",
                       bad.start, bad.end)
        if cat == "transform":
            return D.TransformItem(name, stype, args, st.comments, st.start, st.end)
        if cat == "attribute":
            return D.AttributeItem(name, stype, args, st.comments, st.start, st.end)
        self.error(CharliNameError, f"`{name}` is an operation: it follows a primitive or a cast, as in "
                   f"`grid cast to mesh {name}(...)`", head.start, head.end)
        return None

    def modifiers(self, calls: list[S.Call], scope: Scope) -> list[D.Modifier]:
        out = []
        reg = self.registry
        for c in calls:
            args = self.args(c.args, scope)
            stype = reg.transforms.get(c.name) or reg.attributes.get(c.name) or reg.operations.get(c.name)
            if stype is None:
                binding = scope.lookup(c.name)
                if binding is not None:
                    self.error(CharliNameError, f"`{c.name}` is {self.describe(binding)}: only transforms, "
                               "attributes and operations can follow a statement", c.start, c.end,
                               hint="write an instance as a statement of its own, ending with `;`")
                elif reg.primitives.get(c.name) is not None:
                    self.error(CharliNameError, f"`{c.name}` is a primitive: only transforms, attributes "
                               "and operations can follow a statement", c.start, c.end,
                               hint="did you forget a `;` before it?")
                else:
                    self.error(CharliNameError, f"unknown transform, attribute or operation `{c.name}`",
                               c.start, c.start + len(c.name), hint=did_you_mean(
                                   c.name, [*reg.transforms, *reg.attributes, *reg.operations]))
                continue
            self.check_args(stype, c.name, args, c.start, c.end)
            out.append(D.Modifier(c.name, stype, args, c.start, c.end))
        return out

    def check_operations(self, modifiers: list[D.Modifier], ptype, name: str) -> None:
        """Operations may only follow a primitive of the type they apply to, or a cast to it."""
        for m in modifiers:
            if m.category != "operation":
                continue
            target = m.type.applies_to
            if ptype is None or ptype.name != target:
                self.error(CharliNameError, f"`{m.name}` is an operation on {target}; `{name}` is not a "
                           f"{target}", m.start, m.end, hint=f"cast it first: `{name} cast to {target} "
                           f"{m.name}(...)`")

    def cast(self, spec: S.CastSpec, scope: Scope) -> D.Cast | None:
        target = self.registry.primitives.get(spec.target)
        modifiers = self.modifiers(spec.modifiers, scope)
        if target is None:
            self.error(CharliNameError, f"cannot cast to `{spec.target}`: it is not a primitive type",
                       spec.start, spec.end, hint=did_you_mean(spec.target, self.registry.primitives))
        else:
            self.check_operations(modifiers, target, spec.target)
        nxt = self.cast(spec.next, scope) if spec.next is not None else None
        return D.Cast(spec.target, modifiers, nxt, spec.start, spec.end)

    # -------------------------------------------------------------------- arguments
    def args(self, args: list[E.Expr] | None, scope: Scope) -> list[E.Expr] | None:
        """The resolved arguments: the syntax tree's own list when each resolves to itself (numbers,
        strings, points of them), as the nodes are shared; else a new list."""
        if args is None:
            return None
        Number = E.Number
        for a in args:
            if type(a) is not Number:
                break
        else:
            return args  # (numbers, the commonest arguments, resolve to themselves)
        expr = self.expr
        out = None
        for i, a in enumerate(args):
            r = expr(a, scope)
            if out is not None:
                out.append(r)
            elif r is not a:
                out = args[:i]
                out.append(r)
        return args if out is None else out

    def check_args(self, stype, name: str, args: list[E.Expr] | None, start: int, end: int) -> None:
        params = stype.params
        sig = self.signatures.get(stype)
        if sig is None:
            lo, hi = arity(params)
            sig = self.signatures[stype] = (lo, hi, all(p.kind == "number" and not p.choices for p in params))
        lo, hi, numbers = sig
        n = len(args) if args else 0
        if numbers and lo <= n and (hi is None or n <= hi):  # (numbers, the commonest arguments, fit)
            for arg in args or ():
                if type(arg) is not E.Number:
                    break
            else:
                return
        if n < lo or (hi is not None and n > hi):
            want = (f"{lo}" if lo == hi else f"{lo} to {hi}" if hi is not None else f"at least {lo}")
            self.error(CharliArityError, f"`{name}` takes {want} argument{'s' if want != '1' else ''} "
                       f"({signature_text(params)}), got {n}", start, end)
            return
        for i, arg in enumerate(args or ()):
            p = params[min(i, len(params) - 1)]
            k = kind_of(arg)
            if k is not None and k != p.kind:
                self.error(CharliArityError, f"argument {i + 1} of `{name}` ({p.name}) must be "
                           f"{_article(p.kind)}, not {_article(k)}", arg.start, arg.end)
            elif p.choices and type(arg) is E.String and arg.value not in p.choices:
                self.error(CharliArityError, f"argument {i + 1} of `{name}` must be one of "
                           + ", ".join(f'"{c}"' for c in p.choices) + f', not "{arg.value}"',
                           arg.start, arg.end, hint=did_you_mean(arg.value, p.choices))

    def check_model_arity(self, node: D.Node, args, start: int, end: int) -> None:
        n = len(args) if args else 0
        if n != len(node.params):
            names = ", ".join(p.name for p in node.params)
            self.error(CharliArityError, f"model `{node.name}` takes {_count(len(node.params))}"
                       + (f" ({names})" if names else "") + f", got {n}", start, end)

    def check_model_arguments(self) -> None:
        """A parameter instanced as a model must be given a model, not a number (known after resolving)."""
        for use, node in self.model_uses:
            for i, arg in enumerate(use.args or ()):
                if i < len(node.params) and getattr(node.params[i], "as_model", False):
                    k = kind_of(arg)
                    if k is not None and k != "model":
                        self.error(CharliArityError, f"argument {i + 1} of `{node.name}` "
                                   f"({node.params[i].name}) is instanced as a model, so it must be a "
                                   f"model, not {_article(k)}", arg.start, arg.end)

    # -------------------------------------------------------------------- expressions
    def expr(self, e: E.Expr, scope: Scope) -> E.Expr:
        t = type(e)
        if t is E.Number or t is E.String:
            return e
        if t is E.Name:
            return self.name(e, scope)
        if t is E.Binary:
            return self.binary(e, scope)
        if t is E.Unary:
            operand = self.expr(e.operand, scope)
            return e if operand is e.operand else E.Unary(e.op, operand, e.start, e.end)
        if t is E.Point:
            x, y, z = self.expr(e.x, scope), self.expr(e.y, scope), self.expr(e.z, scope)
            if x is e.x and y is e.y and z is e.z:
                return e
            return E.Point(x, y, z, e.start, e.end)
        if t is E.Pseudo:
            if e.id == "limit" and scope.node.parent is None:
                self.error(CharliNameError, "`limit` is the recursion counter of a definition: it has no "
                           "value outside one", e.start, e.end)
            return e
        if t is E.CallExpr:
            return self.call_expr(e, scope)
        if t is E.ChannelRef:
            return self.channel(e, scope)
        if t is E.Interp:
            return self.interp(e, scope)
        raise TypeError(f"unknown expression {e!r}")  # a bug in the parser, not user input

    def binary(self, e: E.Binary, scope: Scope) -> E.Expr:
        """`a op b`, a left-deep chain (`1 + 2 + ... + n`) walked down its left operands and
        resolved from the innermost out, so that a 100,000-term sum needs no deep recursion."""
        spine = []
        while type(e) is E.Binary:
            spine.append(e)
            e = e.left
        left = self.expr(e, scope)
        for b in reversed(spine):
            right = self.expr(b.right, scope)
            left = b if left is b.left and right is b.right else E.Binary(b.op, left, right, b.start, b.end)
        return left

    def name(self, e: E.Name, scope: Scope) -> E.Expr:
        binding = scope.lookup(e.id)
        t = type(binding)
        if t is D.Variable or t is D.Parameter or t is D.LoopVar:
            return E.VarRef(e.id, binding, e.start, e.end)
        if t is D.Node:
            value = E.ModelValue(e.id, binding, None, e.start, e.end)
            self.check_model_arity(binding, None, e.start, e.end)
            return value
        reg = self.registry
        stype = reg.statement_type(e.id)
        if stype is not None:
            self.error(CharliNameError, f"`{e.id}` is {_CATEGORY_NOUN[stype.category]}, not a value",
                       e.start, e.end)
        elif e.id in reg.builtins:
            self.error(CharliNameError, f"`{e.id}` is a function: call it, as in `{e.id}(x)`", e.start, e.end)
        else:
            self.unknown(e.id, e.start, e.end, scope, "variable")
        return e

    def call_expr(self, e: E.CallExpr, scope: Scope) -> E.Expr:
        args = [self.expr(a, scope) for a in e.args]
        binding = scope.lookup(e.name)
        if type(binding) is D.Node:
            self.check_model_arity(binding, args, e.start, e.end)
            value = E.ModelValue(e.name, binding, args, e.start, e.end)
            self.model_uses.append((value, binding))
            return value
        if binding is not None:
            self.error(CharliNameError, f"`{e.name}` is {self.describe(binding)}, not a function",
                       e.start, e.end)
            return e
        builtin = self.registry.builtins.get(e.name)
        if builtin is not None:
            n = len(args)
            if n < builtin.min_args or n > builtin.max_args:
                want = (str(builtin.min_args) if builtin.min_args == builtin.max_args else
                        f"at least {builtin.min_args}" if builtin.max_args > 64 else
                        f"{builtin.min_args} to {builtin.max_args}")
                self.error(CharliArityError, f"`{e.name}` takes {want} argument"
                           f"{'' if want == '1' else 's'}, got {n}", e.start, e.end)
            for a in args:
                k = kind_of(a)
                if k is not None and k != "number":
                    self.error(CharliArityError, f"`{e.name}` takes numbers, not {_article(k)}", a.start, a.end)
            return E.BuiltinCall(e.name, builtin, args, e.start, e.end)
        stype = self.registry.statement_type(e.name)
        if stype is not None:
            self.error(CharliNameError, f"`{e.name}` is {_CATEGORY_NOUN[stype.category]}: it is a statement, "
                       "not a value", e.start, e.end)
        else:
            self.unknown(e.name, e.start, e.start + len(e.name), scope, "function or model",
                         extra_names=self.registry.builtins)
        return e

    def interp(self, e: E.Interp, scope: Scope) -> InterpolatorTrack:
        cues = e.cues
        Number = E.Number
        plain = True
        for k, c in enumerate(cues):
            if type(c.value) is Number and type(c.time) is Number:  # (baked cues: nothing to resolve)
                continue
            plain = False
            value = self.expr(c.value, scope)
            time = self.expr(c.time, scope)
            if value is not c.value or time is not c.time:
                if cues is e.cues:
                    cues = list(cues)
                cues[k] = E.Cue(value, time, c.unit, c.start, c.end)
        fns = []
        shared_fns = self.plain_fns
        for f in e.fns:
            if not f.args:  # one InterpFn for every use of a function without arguments
                shared = shared_fns.get(f.name)
                if shared is not None:
                    fns.append(shared)
                    continue
            fn = self.registry.interpolations.get(f.name)
            args = tuple(self.expr(a, scope) for a in f.args)
            if fn is None:
                self.error(CharliNameError, f"unknown interpolation function `{f.name}`", f.start,
                           f.start + len(f.name), hint=did_you_mean(f.name, self.registry.interpolations)
                           or "the shipped ones are " + ", ".join(sorted(self.registry.interpolations)))
            else:
                self.check_args(fn, f.name, args, f.start, f.end)
            made = InterpFn(f.name, fn, args, f.start, f.end)
            if not f.args and fn is not None:
                shared_fns[f.name] = made
            fns.append(made)
        track = InterpolatorTrack(cues, fns, e.start, e.end)
        track.plain = plain
        return track

    def control(self, c: S.ControlDecl, scope: Scope) -> D.Control | None:
        """A `control` declaration: its kind looked up, its arguments resolved and checked."""
        kind = self.registry.controllers.get(c.kind)
        args = [self.expr(a, scope) for a in c.args]
        if kind is None:
            self.error(CharliNameError, f"unknown controller `{c.kind}`", c.kind_start, c.kind_start + len(c.kind),
                       hint=did_you_mean(c.kind, self.registry.controllers)
                       or "the shipped ones are " + ", ".join(sorted(self.registry.controllers)))
            return None
        self.check_args(kind, c.kind, args, c.kind_start, c.end if not c.args else c.args[-1].end + 1)
        for a in args:
            for sub in walk_expr(a):
                if type(sub) is E.VarRef or type(sub) is ControllerTrack:
                    self.error(CharliNameError, "a controller's arguments are evaluated as it steps, so they "
                               "may use numbers, strings, points, interpolations, `time` and `frame`, but not "
                               f"`{write_expr(sub)}`", sub.start, sub.end)
        return D.Control(c.name, c.kind, kind, args, c.comments, c.start, c.end)

    def channel(self, e: E.ChannelRef, scope: Scope) -> E.Expr:
        """`name.channel[index]`: a value a declared controller writes."""
        binding = scope.lookup(e.controller)
        name_end = e.start + len(e.controller)
        if type(binding) is not D.Control:
            if binding is None:
                self.unknown(e.controller, e.start, name_end, scope, "controller",
                             extra=" (declare it with `control`)")
            else:
                self.error(CharliNameError, f"`{e.controller}` is {self.describe(binding)}, not a controller: "
                           "only controllers have channels (`name.channel`)", e.start, name_end)
            return e
        kind = binding.kind
        indexed = kind.channels.get(e.channel)
        if indexed is None:
            self.error(CharliNameError, f"controller `{e.controller}` ({binding.kind_name}) has no channel "
                       f"`{e.channel}`", name_end + 1, e.end,
                       hint=did_you_mean(e.channel, kind.channels)
                       or "its channels are " + ", ".join(kind.channels))
            return e
        index = self.expr(e.index, scope) if e.index is not None else None
        if indexed and index is None:
            self.error(CharliArityError, f"channel `{e.controller}.{e.channel}` holds one value per "
                       f"{kind.item_noun}: index it, as in `{e.controller}.{e.channel}[i]` (from 1)",
                       e.start, e.end)
        elif not indexed and index is not None:
            self.error(CharliArityError, f"channel `{e.controller}.{e.channel}` holds a single value: "
                       "it takes no index", e.start, e.end)
        elif index is not None and kind_of(index) not in (None, "number"):
            self.error(CharliArityError, "an index must be a number", index.start, index.end)
        return ControllerTrack(binding, e.controller, e.channel, index, e.start, e.end)

    def limit_expr(self, e: E.Expr, scope: Scope) -> E.Expr:
        resolved = self.expr(e, scope)
        for sub in walk_expr(resolved):
            if type(sub) is E.VarRef or (type(sub) is E.Pseudo and sub.id == "limit"):
                name = sub.name if type(sub) is E.VarRef else "limit"
                self.error(CharliNameError, f"a limit is evaluated when a traversal starts, so it may use "
                           f"numbers, interpolations, `time` and `frame`, but not `{name}`",
                           sub.start, sub.end)
        return resolved

    # -------------------------------------------------------------------- messages
    def describe(self, binding) -> str:
        return {D.Node: "a model", D.Variable: "a variable", D.Parameter: "a parameter",
                D.LoopVar: "a loop variable", D.Control: "a controller"}.get(type(binding), "a name")

    def unknown(self, name: str, start: int, end: int, scope: Scope, what: str, extra: str = "",
                extra_names=()) -> None:
        candidates = [*scope.visible(), *self.registry.statement_names(), *extra_names]
        self.error(CharliNameError, f"unknown {what} `{name}`{extra}", start, end,
                   hint=did_you_mean(name, candidates))


def _article(kind: str) -> str:
    return {"number": "a number", "point": "a point", "string": "a string", "model": "a model"}.get(kind, kind)


def scope_for(node: D.Node, loop_vars=()) -> Scope:
    """The names visible inside a node's body (and inside `for` loops given by their loop variables)."""
    chain = []
    n: D.Node | None = node
    while n is not None:
        chain.append(n)
        n = n.parent
    scope: Scope | None = None
    for n in reversed(chain):
        scope = Scope(scope, n)
        for d in n.definitions:
            scope.names[d.name] = d
        for v in n.variables:
            scope.names[v.name] = v
        for c in n.controls:
            scope.names[c.name] = c
        for p in n.params:
            scope.names[p.name] = p
    for lv in loop_vars:
        inner = Scope(scope, node)
        inner.names[lv.name] = lv
        scope = inner
    return scope


def resolve_snippet(text: str, filename: str, registry, read, leftover: str, resolve_it):
    """Parse a piece of Charli with `read(parser)`, insist that nothing follows it (else the error
    `leftover`), and resolve it with `resolve_it(resolver, tree)`; every error is raised together.
    The edits' way in: a statement, an expression, a definition or a modifier list written as text."""
    source = Source.of(text, filename)
    errors = ErrorList()
    parser = Parser(tokenize(source, errors), errors)
    tree = result = None
    if not errors:
        try:
            tree = read(parser)
            if parser.kinds[parser.i] != "EOF":
                parser.error(leftover)
        except Bail:
            pass
    if tree is not None and not errors:
        result = resolve_it(Resolver(source, registry, errors), tree)
    if errors or result is None:
        raise errors[0] if len(errors) == 1 else CharliErrors(errors)
    return result


def resolve_statement(text: str, node: D.Node, registry, loop_vars=(), filename: str = "<edit>") -> D.Item:
    """One statement, written as Charli, resolved in the scope of a node's body."""
    def resolve_it(r: Resolver, stmt):
        item = r.stmt(stmt, scope_for(node, loop_vars))
        r.check_model_arguments()
        return item

    text = text if text.rstrip().endswith(";") else text.rstrip() + ";"
    return resolve_snippet(text, filename, registry, lambda p: p.statement_semi(), "write one statement here",
                            resolve_it)


def resolve_expression(text: str, node: D.Node, registry, loop_vars=(), filename: str = "<edit>") -> E.Expr:
    """One expression, written as Charli, resolved in the scope of a node's body."""
    def resolve_it(r: Resolver, expr):
        return r.expr(expr, scope_for(node, loop_vars))

    return resolve_snippet(text, filename, registry, lambda p: p.expr(), "expected the end of the expression",
                            resolve_it)


def resolve(tree: S.Script, source: Source, registry, errors: list[CharliError],
            consume: bool = False, includer=None) -> D.Description:
    """Resolve a syntax tree into a scene description; errors are appended to `errors`.

    `consume`: the tree is the caller's to drop, and each statement is taken out of it as it is
    resolved, so that the nodes the description does not share are freed one statement at a time
    and their memory serves the next (freed together at the end, a million of them would leave it
    strewn with the description's nodes, held by the process yet too fragmented to give back).
    """
    return Resolver(source, registry, errors, consume, includer).resolve(tree)
