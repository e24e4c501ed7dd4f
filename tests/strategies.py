"""Hypothesis strategies: random valid Charli scripts, animated or not.

`scripts()` draws source text that resolves without errors: definitions with
parameters, variables and nested definitions, recursion with limits, `if` and
`for` on constant or varying values, interpolations inside points and
expressions, models passed as arguments, prototypes and comments. Expressions
are kept safe to evaluate (no division by zero, no overflow), so the kernel's
tests can traverse what this draws.
"""

from __future__ import annotations

from hypothesis import strategies as st

PRIMITIVES = [
    ("cube", ["n"]), ("sphere", ["n"]), ("cylinder", ["n", "n"]), ("cone", ["n", "n"]),
    ("line", ["p", "p"]), ("polygon", ["p", "p", "p"]), ("polyline", ["p", "p", "p"]),
]
TRANSFORMS = [("translate", ["n", "n", "n"]), ("translatex", ["n"]), ("translatey", ["n"]),
              ("rotatex", ["n"]), ("rotatey", ["n"]), ("rotatez", ["n"]), ("scale", ["n", "n", "n"]),
              ("scalexyz", ["n"]), ("rotate", ["n", "axis"])]
ATTRIBUTES = [("colour", ["n", "n", "n"]), ("opacity", ["n"]), ("shininess", ["n"])]
FUNCTIONS = ["linear", "step", "ease", "easein", "easeout", "spline", "tcb(0.5, -0.5, 0.25)",
             "bezier(0.42, 0, 0.58, 1)"]
COMMENTS = ["// a comment", "// another one: with punctuation, ; and { }", "/* a block comment */"]


def number(draw) -> str:
    v = draw(st.one_of(st.integers(-5, 5), st.floats(-10, 10, allow_nan=False).map(lambda x: round(x, 3))))
    return repr(v) if not isinstance(v, int) else str(v)


class Gen:
    """Draws one script, keeping track of the names in scope."""

    def __init__(self, draw, animated: bool) -> None:
        self.draw = draw
        self.animated = animated
        self.counter = 0

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    # ---------------------------------------------------------------- expressions
    def expr(self, names: list[str], depth: int = 0, in_def: bool = False) -> str:
        d = self.draw
        choices = ["num", "num"]
        if names:
            choices += ["name", "name"]
        if depth < 2:
            choices += ["bin", "unary", "call", "paren"]
            if self.animated:
                choices += ["interp", "time"]
        if in_def:
            choices.append("limit")
        kind = d(st.sampled_from(choices))
        if kind == "num":
            return number(d)
        if kind == "name":
            return d(st.sampled_from(names))
        if kind == "time":
            return d(st.sampled_from(["time", "frame / 24", "time * 30"]))
        if kind == "limit":
            return "limit"
        sub = lambda: self.expr(names, depth + 1, in_def)  # noqa: E731
        if kind == "bin":
            op = d(st.sampled_from(["+", "-", "*", "%", "<", ">", "=", "neq", "leq", "geq", "&", "|"]))
            if op == "%":
                return f"{sub()} % (2 + abs({sub()}))"
            return f"{sub()} {op} {sub()}"
        if kind == "unary":
            return d(st.sampled_from(["-", "!"])) + f"({sub()})"
        if kind == "paren":
            return f"({sub()})"
        if kind == "call":
            fn = d(st.sampled_from(["sin", "cos", "abs", "min", "max", "clamp", "floor", "mix"]))
            n = {"clamp": 3, "mix": 3, "min": 2, "max": 2}.get(fn, 1)
            if fn == "clamp":
                return f"clamp({sub()}, -3, 3)"
            return f"{fn}({', '.join(sub() for _ in range(n))})"
        return self.interp(names, depth, in_def)

    def interp(self, names: list[str], depth: int, in_def: bool) -> str:
        d = self.draw
        n = d(st.integers(2, 4))
        times = sorted(d(st.lists(st.integers(0, 96), min_size=n, max_size=n)))
        parts = []
        for i, t in enumerate(times):
            value = self.expr(names, depth + 1, in_def)
            spec = f"at frame {t}" if d(st.booleans()) else f"at {t / 24!r} sec"
            cue = f"{value} {spec}"
            parts.append(cue if i == 0 else f"{d(st.sampled_from(FUNCTIONS))} {cue}")
        return "{ " + " ".join(parts) + " }"

    def arg(self, kind: str, names: list[str], in_def: bool) -> str:
        if kind == "n":
            return self.expr(names, 1, in_def)
        if kind == "axis":
            return self.draw(st.sampled_from(["<0, 1, 0>", "<1, 0, 0>", "<1, 1, 0>"]))
        # the parts of a point are additive expressions: parenthesise each one
        return f"<({self.expr(names, 1, in_def)}), ({self.expr(names, 1, in_def)}), ({self.expr(names, 1, in_def)})>"

    def call(self, table, names: list[str], in_def: bool) -> str:
        name, kinds = self.draw(st.sampled_from(table))
        return f"{name}({', '.join(self.arg(k, names, in_def) for k in kinds)})"

    # ---------------------------------------------------------------- statements
    def comment(self, indent: str) -> str:
        if self.draw(st.integers(0, 5)) == 0:
            return f"{indent}{self.draw(st.sampled_from(COMMENTS))}\n"
        return ""

    def modifiers(self, names: list[str], in_def: bool) -> str:
        d = self.draw
        mods = [self.call(d(st.sampled_from([TRANSFORMS, TRANSFORMS, ATTRIBUTES])), names, in_def)
                for _ in range(d(st.integers(0, 3)))]
        return "".join(" " + m for m in mods)

    def statement(self, scope: dict, indent: str, depth: int) -> str:
        d = self.draw
        names, models, variables = scope["names"], scope["models"], scope["vars"]
        in_def = scope["in_def"]
        kinds = ["prim", "prim", "transform", "attribute"]
        if models:
            kinds += ["instance", "instance"]
        if variables:
            kinds.append("assign")
        if scope.get("model_params"):
            kinds.append("param_instance")
        if depth < 2:
            kinds += ["if", "for"]
        kind = d(st.sampled_from(kinds))
        c = self.comment(indent)
        if kind == "prim":
            if d(st.integers(0, 6)) == 0:  # a cast with animatable operations
                ops = (f" select(<0, 1, 0>) range(1 + abs({self.expr(names, 1, in_def)}))"
                       f" pull({self.expr(names, 1, in_def)})")
                return (f"{c}{indent}sphere(1){self.modifiers(names, in_def)} cast to mesh"
                        f"{ops if d(st.booleans()) else ''};\n")
            return f"{c}{indent}{self.call(PRIMITIVES, names, in_def)}{self.modifiers(names, in_def)};\n"
        if kind == "transform":
            return f"{c}{indent}{self.call(TRANSFORMS, names, in_def)};\n"
        if kind == "attribute":
            return f"{c}{indent}{self.call(ATTRIBUTES, names, in_def)};\n"
        if kind == "assign":
            return f"{c}{indent}{d(st.sampled_from(variables))} = {self.expr(names, 0, in_def)};\n"
        if kind == "param_instance":
            return f"{c}{indent}{d(st.sampled_from(scope['model_params']))}{self.modifiers(names, in_def)};\n"
        if kind == "instance":
            name, params, model_params = d(st.sampled_from(models))
            args = []
            for p in range(params):
                if p in model_params:
                    leaf = [m for m in models if not m[2]]
                    if not leaf:
                        args.append(None)
                        continue
                    mname, mparams, _ = d(st.sampled_from(leaf))
                    args.append(mname if mparams == 0 else
                                f"{mname}({', '.join(self.expr(names, 1, in_def) for _ in range(mparams))})")
                else:
                    args.append(self.expr(names, 1, in_def))
            if None in args:
                return f"{c}{indent}{self.call(PRIMITIVES, names, in_def)};\n"
            arglist = f"({', '.join(args)})" if params else ""
            cast = " cast to mesh" if not model_params and d(st.integers(0, 8)) == 0 else ""
            return f"{c}{indent}{name}{arglist}{self.modifiers(names, in_def)}{cast};\n"
        inner = indent + "    "
        if kind == "if":
            then = "".join(self.statement(scope, inner, depth + 1) for _ in range(d(st.integers(1, 2))))
            text = f"{c}{indent}if ({self.expr(names, 1, in_def)})\n{then}"
            if d(st.booleans()):
                text += f"{indent}else\n" + "".join(self.statement(scope, inner, depth + 1)
                                                      for _ in range(d(st.integers(1, 2))))
            return text + f"{indent}end;\n"
        var = self.fresh("i")
        inner_scope = dict(scope, names=[*names, var])
        body = "".join(self.statement(inner_scope, inner, depth + 1) for _ in range(d(st.integers(1, 2))))
        first = d(st.integers(-1, 2))
        last = self.expr(names, 1, in_def) if d(st.booleans()) else str(d(st.integers(-1, 3)))
        return f"{c}{indent}for {var} = {first} to clamp({last}, -2, 3)\n{body}{indent}end;\n"

    # ---------------------------------------------------------------- definitions
    def definition(self, outer: dict, indent: str, depth: int) -> tuple[str, tuple]:
        d = self.draw
        name = self.fresh("m")
        nparams = d(st.integers(0, 2))
        params = [self.fresh("p") for _ in range(nparams)]
        model_params = set()
        if nparams and depth == 0 and d(st.integers(0, 2)) == 0:
            model_params.add(nparams - 1)
        numeric = [p for i, p in enumerate(params) if i not in model_params]
        inner = indent + "    "
        text = self.comment(indent) + f"{indent}def {name}" + (f"({', '.join(params)})" if params else "") + "\n"
        variables = []
        for _ in range(d(st.integers(0, 2))):
            v = self.fresh("v")
            init = f" = {self.expr(outer['names'] + numeric + variables, 1, True)}" if d(st.booleans()) else ""
            text += f"{inner}var {v}{init};\n"
            variables.append(v)
        recursive = d(st.integers(0, 2)) == 0 and not model_params
        me = (name, nparams, frozenset(model_params))
        scope = {"names": outer["names"] + numeric + variables, "models": list(outer["models"]),
                 "vars": outer["vars"] + variables, "in_def": True,
                 "model_params": [params[i] for i in model_params]}
        if depth < 1 and d(st.booleans()):
            sub_text, sub = self.definition(scope, inner, depth + 1)
            text += sub_text
            scope["models"].append(sub)
        if recursive:
            scope["models"].append(me)
        for _ in range(d(st.integers(1, 3))):
            text += self.statement(scope, inner, 0)
        if d(st.integers(0, 3)) == 0:
            text += f"{inner}prototype cube(1) scale(1, 2, 1);\n"
        if recursive or d(st.booleans()):
            limit = d(st.sampled_from(["1", "2", "3"] + (["{ 1 at 0 sec step 3 at 1 sec }"] if self.animated else [])))
            text += f"{inner}limit {limit};\n"
        text += f"{indent}end;\n"
        return text, me

    def script(self) -> str:
        d = self.draw
        top_vars = [self.fresh("g") for _ in range(d(st.integers(0, 2)))]
        text = ""
        names: list[str] = []
        for v in top_vars:
            init = f" = {self.expr(names, 1)}" if d(st.booleans()) else ""
            text += f"var {v}{init};\n"
            names.append(v)
        scope = {"names": names, "models": [], "vars": top_vars, "in_def": False, "model_params": []}
        for _ in range(d(st.integers(0, 3))):
            def_text, me = self.definition(scope, "", 0)
            text += def_text
            scope["models"].append(me)
        for _ in range(d(st.integers(1, 4))):
            text += self.statement(scope, "", 0)
        return text


@st.composite
def scripts(draw, animated: bool = True) -> str:
    """A random valid Charli script (animated: with interpolations and `time`)."""
    return Gen(draw, animated).script()


# ---------------------------------------------------------------------------- loops


class LoopGen(Gen):
    """Draws a script whose work is in `for` loops: nested loops, `if`s on the loop variables or on
    time, loop variables in animated expressions (`rotatey(time * 30 * (i % 2 = 1))`), bounds that
    vary, accumulator variables, loops inside recursion, and models called with loop variables."""

    def lane_expr(self, lanes: list[str], names: list[str]) -> str:
        """An expression of the loop variables, animated or not."""
        d = self.draw
        i = d(st.sampled_from(lanes))
        kind = d(st.sampled_from(["cond", "cond", "scaled", "plain", "track", "mixed"]))
        if kind == "cond":
            j = d(st.sampled_from(lanes))
            return (f"time * {d(st.integers(10, 90))} * ({i} % {d(st.integers(2, 3))} = {d(st.integers(0, 1))}"
                    f" {d(st.sampled_from(['&', '|']))} {j} > {d(st.integers(0, 2))})")
        if kind == "scaled":
            return f"time * {d(st.integers(5, 60))} * {i}"
        if kind == "plain":
            return f"{i} * {d(st.integers(1, 4))} - {d(st.integers(0, 3))}"
        if kind == "track":
            return f"{{ 0 at 0 sec linear {i} * 20 at {d(st.integers(1, 4))} sec }}"
        return f"floor({i} / 2) + {self.expr(names, 1)}"

    def cube(self, lanes: list[str], names: list[str], indent: str) -> str:
        d = self.draw
        prim = d(st.sampled_from(["cube(0.5)", "sphere(0.3)", "cube(0.2)", f"cube(0.1 + abs({lanes[0]}) / 10)"]))
        mods = []
        for _ in range(d(st.integers(1, 3))):
            t = d(st.sampled_from(["rotatey", "rotatex", "translatex", "translatey", "scalexyz", "translate",
                                   "colour"]))
            if t == "translate":
                mods.append(f"translate({self.lane_expr(lanes, names)}, {d(st.sampled_from(lanes))}, 0)")
            elif t == "scalexyz":
                mods.append(f"scalexyz(1 + abs({self.lane_expr(lanes, names)}) / 100)")
            elif t == "colour":
                mods.append(f"colour({d(st.sampled_from(lanes))} % 2, 0.5, {self.expr(names, 1)} % 1)")
            else:
                mods.append(f"{t}({self.lane_expr(lanes, names)})")
        return f"{indent}{prim} {' '.join(mods)};\n"

    def body(self, lanes: list[str], names: list[str], models: list, indent: str, depth: int, acc: list) -> str:
        d = self.draw
        out = ""
        for _ in range(d(st.integers(1, 3))):
            kinds = ["cube", "cube"]
            if models:
                kinds += ["call", "call"]
            if acc:
                kinds.append("acc")
            if depth < 2:
                kinds += ["for", "if", "if_time"]
            if not self.plain:
                kinds.append("bare")
            kind = d(st.sampled_from(kinds))
            inner = indent + "    "
            if kind == "cube":
                out += self.cube(lanes, names, indent)
            elif kind == "bare":
                out += f"{indent}{d(st.sampled_from(['translatex', 'rotatez']))}({d(st.sampled_from(lanes))} * 0.1);\n"
            elif kind == "acc":
                v = d(st.sampled_from(acc))
                value = d(st.sampled_from([f"{v} + {d(st.sampled_from(lanes))}", f"{v} + 1",
                                           f"{v} + time", f"{d(st.sampled_from(lanes))} * 2"]))
                out += f"{indent}{v} = {value};\n"
                out += f"{indent}cube(0.1) translatey({v}) rotatey(time * {d(st.integers(1, 9))});\n"
            elif kind == "call":
                name, arity = d(st.sampled_from(models))
                args = []
                for _ in range(arity):
                    args.append(d(st.sampled_from([d(st.sampled_from(lanes)), "0", self.lane_expr(lanes, names),
                                                   "{ 0 at 0 sec linear 90 at 2 sec }"])))
                mods = d(st.sampled_from(["", f" translatex({d(st.sampled_from(lanes))})",
                                          " rotatey(time * 20)"]))
                out += f"{indent}{name}({', '.join(args)}){mods};\n"
            elif kind == "for":
                var = self.fresh("j")
                first = d(st.integers(-1, 1))
                last = d(st.sampled_from([str(d(st.integers(0, 3))), d(st.sampled_from(lanes)),
                                          "{ 0 at 0 sec step 3 at 1 sec }", "floor(time * 2) % 4",
                                          f"{d(st.sampled_from(lanes))} + floor(time)"]))
                out += f"{indent}for {var} = {first} to clamp({last}, -1, 4)\n"
                out += self.body([*lanes, var], [*names, var], models, inner, depth + 1, acc)
                out += f"{indent}end;\n"
            else:
                i = d(st.sampled_from(lanes))
                if kind == "if":
                    cond = f"{i} % {d(st.integers(2, 3))} = {d(st.integers(0, 1))}"
                else:
                    cond = d(st.sampled_from([f"time > {i} * 0.3", f"frame % 3 = {i} % 3", f"time * {i} > 1"]))
                out += f"{indent}if ({cond})\n" + self.body(lanes, names, models, inner, depth + 1, acc)
                if d(st.booleans()):
                    out += f"{indent}else\n" + self.body(lanes, names, models, inner, depth + 1, acc)
                out += f"{indent}end;\n"
        return out

    plain = False  # no bare transforms and no accumulators (an edit inside the loops is followed in place)

    def loop_script(self) -> str:
        d = self.draw
        text = ""
        models: list = []
        if d(st.booleans()):  # a model called with loop variables
            text += ("def tile(a, b, s)\n    cube(0.3) rotatey(s) translate(a, 0, b);\n"
                     + ("    for k = 0 to 1\n        sphere(0.1) translatey(k + a) rotatez(s * k);\n    end;\n"
                        if d(st.booleans()) else "")
                     + "end;\n")
            models.append(("tile", 3))
        if d(st.booleans()):  # a loop inside recursion
            text += ("def branch(n)\n    cube(0.2) translatey(n);\n    for k = 1 to 2\n"
                     f"        branch(n + k) rotatey(k * 120 + time * {d(st.integers(0, 40))}) scalexyz(0.5);\n"
                     "    end;\n    limit 2;\nend;\n")
            models.append(("branch", 1))
        acc = [self.fresh("acc") for _ in range(d(st.integers(0, 0 if self.plain else 1)))]
        text += "def field\n" + "".join(f"    var {v} = 0;\n" for v in acc)
        i = self.fresh("i")
        last = d(st.sampled_from(["3", "5", "{ 1 at 0 sec step 4 at 1 sec }", "2 + floor(time * 3) % 3"]))
        text += f"    for {i} = 0 to {last}\n"
        text += self.body([i], [i], models, "        ", 0, acc)
        text += "    end;\n"
        if acc:
            text += f"    cube(0.4) translatex({acc[0]}) rotatey(time * 10);\n"
        text += "end;\nfield;\n"
        if d(st.booleans()):
            text += "field translatez(-3) rotatey(time * 15);\n"
        return text


@st.composite
def loop_scripts(draw, plain: bool = False) -> str:
    """A random valid script whose animation is inside `for` loops (see `LoopGen`); `plain`: without
    bare transforms and accumulators."""
    gen = LoopGen(draw, True)
    gen.plain = plain
    return gen.loop_script()
