"""The fuzzer's cases: hypothesis strategies that write valid, almost-valid and mutated Charli.

- `valid_scripts()`: the grammar (DESIGN.md §2) with every shipped type,
  builtin and interpolation function, controllers and their channels, casts
  with their operations, model consumers, recursion, long flat expressions,
  and numbers at the edge (1e308, 5e-324, -0, 2^53 + 1, huge loop bounds and
  recursion limits) in any position. Valid to the grammar and to the
  resolver; evaluating them may fail, as a CharliError.
- `almost_valid_scripts()`: a valid script with a few token-level mutations
  (a token deleted, doubled, swapped with its neighbour, or a stray token or
  hostile number put in).
- `mutated_corpus()`: a script of `examples/` or `tests/corpus/` with token,
  line and character mutations, or lines of another file spliced in.
- `cases()`: the mix the campaign runs (`bench/fuzz.py`, `tests/fuzz/test_fuzz.py`).

Randomness comes from hypothesis (a `Random` it seeds where a mutation needs
many draws), so a run with `derandomize=True` is the same run every time.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]

HOSTILE_NUMBERS = ["1e308", "-1e308", "1.7976931348623157e308", "5e-324", "-0", "0", "1e16", "9007199254740993",
                   "1e300", "1e-300", "123456789012345678901234567890", "0.1", "1e30", "-1e30", "4000000",
                   "1e308 * 10", "(0 - 1) ^ 0.5", "1 / 0", "0 / 0", "1e308 + 1e308", "2 ^ 1024",
                   "-(1e308) * 1e308", "1e-320 / 1e300", "3000"]
# name: kinds of its arguments ("n" number, "p" point, "s" string, "m" model)
PRIMITIVES = {"line": "pp", "polyline": "ppp", "polygon": "ppp", "cube": "n", "sphere": "n", "cylinder": "nn",
              "cone": "nn", "torus": "nn", "grid": "nnn", "blob": "pnn", "camera": "n", "pointlight": "n",
              "dirlight": "n", "ambient": "n", "torus ": "", "grid ": "nn"}  # (with a space: defaults)
TRANSFORMS = {"translate": "nnn", "translatex": "n", "translatey": "n", "translatez": "n", "rotatex": "n",
              "rotatey": "n", "rotatez": "n", "rotate": "np", "scale": "nnn", "scalexyz": "n", "lookat": "pp"}
ATTRIBUTES = {"colour": "nnn", "color": "nnn", "hsv": "nnn", "opacity": "n", "shininess": "n",
              "wireframe": "n", "texture": "sn"}
OPERATIONS = {"select": "p", "range": "n", "decay": "d", "pull": "n", "extrude": "nn", "subdivide": "n",
              "smooth": "n", "twist": "n"}
BUILTINS = {"sin": 1, "cos": 1, "tan": 1, "asin": 1, "acos": 1, "atan": 1, "atan2": 2, "sqrt": 1, "abs": 1,
            "floor": 1, "ceil": 1, "round": 1, "min": 2, "max": 2, "clamp": 3, "mix": 3, "pow": 2, "exp": 1,
            "log": 1, "random": 1, "noise": 1}
FUNCTIONS = {"linear": 0, "step": 0, "ease": 0, "easein": 0, "easeout": 0, "spline": 0, "tcb": 3, "bezier": 4,
             "noise": 3}
CONTROLLERS = {"particles": 'sn', "flock": 'sn', "springs": 'sn', "path": "nnPP", "reach": "ssnnN",
               "attachment": "sns"}
CHANNELS = {"particles": ["x[]", "y[]", "alive[]", "opacity[]", "r[]"], "flock": ["x[]", "yaw[]", "pitch[]"],
            "springs": ["x[]", "energy"], "path": ["x", "rz", "distance"], "reach": ["angle[]", "error"],
            "attachment": ["x", "angle", "holder"]}
COMMENTS = ["// a comment", "/* a block */", "// ; { } < > \" tricky"]
BINARY = ["+", "-", "*", "/", "%", "^", "<", ">", "=", "eq", "neq", "leq", "geq", "&", "|"]


class Writer:
    """Writes one script from a `random.Random`: names kept in scope, so what it writes resolves."""

    def __init__(self, rng) -> None:
        self.rng = rng
        self.counter = 0
        self.channels: list[str] = []

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def chance(self, p: float) -> bool:
        return self.rng.random() < p

    # ---------------------------------------------------------------- expressions
    def number(self) -> str:
        r = self.rng
        if self.chance(0.08):
            return r.choice(HOSTILE_NUMBERS)
        if self.chance(0.5):
            return str(r.randint(-5, 5))
        return repr(round(r.uniform(-10, 10), r.randint(0, 4)))

    def expr(self, names: list[str], depth: int = 0, limit: bool = False, time: bool = True) -> str:
        r = self.rng
        roll = r.random()
        if depth >= 3 or roll < 0.35:
            pool = ["num", "num"] + ["name"] * bool(names) * 2 + ["time"] * time + ["limit"] * limit \
                + ["channel"] * bool(self.channels and time)
            kind = r.choice(pool)
            if kind == "num":
                return self.number()
            if kind == "name":
                return r.choice(names)
            if kind == "time":
                return r.choice(["time", "frame", "frame / 24", "time * 30"])
            if kind == "limit":
                return "limit"
            ch = r.choice(self.channels)
            return ch.replace("[]", f"[{r.choice(['1', '2', '3', '0', '1e9', '1.5', '(frame + 1)'])}]")
        if roll < 0.03 and depth < 2:  # a long flat chain (compiled without recursion limits)
            term = self.expr(names, 3, limit, time)
            return "(" + f" {r.choice(BINARY)} ".join([f"({term})"] * r.choice([30, 200, 1500])) + ")"
        if roll < 0.6:
            return f"{self.expr(names, depth + 1, limit, time)} {r.choice(BINARY)} {self.expr(names, depth + 1, limit, time)}"
        if roll < 0.68:
            return r.choice(["-", "!"]) + f"({self.expr(names, depth + 1, limit, time)})"
        if roll < 0.76:
            return f"({self.expr(names, depth + 1, limit, time)})"
        if roll < 0.9:
            name = r.choice(list(BUILTINS))
            return f"{name}({', '.join(self.expr(names, depth + 1, limit, time) for _ in range(BUILTINS[name]))})"
        return self.interp(names, depth + 1, limit, time) if time else self.number()

    def point(self, names, depth: int = 1, limit: bool = False, time: bool = True) -> str:
        point = "<" + ", ".join(f"({self.expr(names, depth + 1, limit, time)})" for _ in range(3)) + ">"
        if time and self.chance(0.1):  # a track of points
            cues = [f"{point} at 0 sec", f"linear {self.point(names, 3, limit, False)} at {self.number()} sec"]
            return "{ " + " ".join(cues) + " }"
        return point

    def interp(self, names, depth: int = 1, limit: bool = False, time: bool = True) -> str:
        r = self.rng
        times = sorted(r.randint(-24, 96) for _ in range(r.randint(2, 4)))
        parts = []
        for i, t in enumerate(times):
            value = self.expr(names, depth + 1, limit, time)
            spec = f"at frame {t}" if self.chance(0.5) else f"at {t / 24!r} sec"
            if i == 0:
                parts.append(f"({value}) {spec}")
                continue
            fn = r.choice(list(FUNCTIONS))
            args = FUNCTIONS[fn] if self.chance(0.8) else r.randint(0, FUNCTIONS[fn])
            call = fn + (f"({', '.join(self.expr(names, 3, limit, time) for _ in range(args))})" if args else "")
            parts.append(f"{call} ({value}) {spec}")
        return "{ " + " ".join(parts) + " }"

    def args(self, kinds: str, names, limit: bool, models=()) -> str:
        out = []
        for k in kinds:
            if k == "n":
                out.append(self.expr(names, 1, limit))
            elif k == "p":
                out.append(self.point(names, 1, limit))
            elif k == "s":
                out.append(self.rng.choice(['"checker"', '""', '"wood"']))
            elif k == "d":
                out.append(self.rng.choice(['"bell"', '"linear"', '"constant"']))
        return "(" + ", ".join(out) + ")"

    def call(self, table: dict, names, limit: bool) -> str:
        name = self.rng.choice(list(table))
        return name.strip() + self.args(table[name], names, limit)

    def modifiers(self, names, limit: bool, operations: bool = False) -> str:
        out = ""
        for _ in range(self.rng.randint(0, 3)):
            table = self.rng.choice([TRANSFORMS, TRANSFORMS, ATTRIBUTES] + [OPERATIONS] * operations)
            out += " " + self.call(table, names, limit)
        return out

    # ---------------------------------------------------------------- statements
    def statement(self, scope: dict, indent: str, depth: int) -> str:
        r = self.rng
        names, limit = scope["names"], scope["in_def"]
        c = f"{indent}{r.choice(COMMENTS)}\n" if self.chance(0.1) else ""
        kinds = ["prim"] * 4 + ["transform", "attribute", "cast"] + ["instance"] * 3 * bool(scope["models"]) \
            + ["assign"] * bool(scope["vars"]) + ["if", "for"] * (depth < 2) + ["consumer"] * bool(scope["leaves"]) \
            + ["big"] * (depth == 0)
        kind = r.choice(kinds)
        if kind == "prim":
            return f"{c}{indent}{self.call(PRIMITIVES, names, limit)}{self.modifiers(names, limit)};\n"
        if kind == "cast":
            ops = self.modifiers(names, limit, operations=True)
            return f"{c}{indent}{self.call(PRIMITIVES, names, limit)}{self.modifiers(names, limit)} cast to mesh{ops};\n"
        if kind == "transform":
            return f"{c}{indent}{self.call(TRANSFORMS, names, limit)};\n"
        if kind == "attribute":
            return f"{c}{indent}{self.call(ATTRIBUTES, names, limit)};\n"
        if kind == "assign":
            return f"{c}{indent}{r.choice(scope['vars'])} = {self.expr(names, 0, limit)};\n"
        if kind == "instance":
            name, params = r.choice(scope["models"])
            arglist = f"({', '.join(self.expr(names, 1, limit) for _ in range(params))})" if params else ""
            cast = " cast to mesh" if self.chance(0.1) else ""
            return f"{c}{indent}{name}{arglist}{self.modifiers(names, limit)}{cast};\n"
        if kind == "consumer":
            a, b = r.choice(scope["leaves"]), r.choice(scope["leaves"])
            if self.chance(0.5):
                return f"{c}{indent}morph({a}, {b}, {self.expr(names, 1, limit)}){self.modifiers(names, limit)};\n"
            return f"{c}{indent}lathe({a}, {self.expr(names, 1, limit)}){self.modifiers(names, limit)};\n"
        if kind == "big":  # a loop as long as a number at the edge makes it
            var = self.fresh("i")
            bound = r.choice(["3000", "1e6", "1e308", "-1e308", "0", "2 ^ 31", "400"])
            return f"{c}{indent}for {var} = 1 to {bound}\n{indent}    cube(1) translatex({var});\n{indent}end;\n"
        inner = indent + "    "
        if kind == "if":
            then = "".join(self.statement(scope, inner, depth + 1) for _ in range(r.randint(1, 2)))
            text = f"{c}{indent}if {self.expr(names, 1, limit)}\n{then}"
            if self.chance(0.5):
                text += f"{indent}else\n" + "".join(self.statement(scope, inner, depth + 1) for _ in range(r.randint(1, 2)))
            return text + f"{indent}end;\n"
        var = self.fresh("i")
        body = "".join(self.statement(dict(scope, names=[*names, var]), inner, depth + 1)
                       for _ in range(r.randint(1, 2)))
        last = self.expr(names, 1, limit) if self.chance(0.5) else str(r.randint(-1, 4))
        return f"{c}{indent}for {var} = {r.randint(-1, 2)} to clamp({last}, -2, 4)\n{body}{indent}end;\n"

    def definition(self, outer: dict, indent: str, depth: int) -> tuple[str, tuple]:
        r = self.rng
        name = self.fresh("m")
        params = [self.fresh("p") for _ in range(r.randint(0, 2))]
        inner = indent + "    "
        text = f"{indent}def {name}" + (f"({', '.join(params)})" if params else "") + "\n"
        variables = []
        for _ in range(r.randint(0, 2)):
            v = self.fresh("v")
            init = f" = {self.expr(outer['names'] + params + variables, 1, True)}" if self.chance(0.6) else ""
            text += f"{inner}var {v}{init};\n"
            variables.append(v)
        me = (name, len(params))
        scope = {"names": outer["names"] + params + variables, "models": list(outer["models"]),
                 "vars": outer["vars"] + variables, "in_def": True, "leaves": list(outer["leaves"])}
        if depth < 1 and self.chance(0.4):
            sub_text, sub = self.definition(scope, inner, depth + 1)
            text += sub_text
            scope["models"].append(sub)
        recursive = self.chance(0.3)
        if recursive:
            scope["models"].append(me)
        for _ in range(r.randint(1, 3)):
            text += self.statement(scope, inner, 0)
        if self.chance(0.2):
            text += f"{inner}prototype {self.call(PRIMITIVES, scope['names'], True)};\n"
        if recursive or self.chance(0.4):
            text += f"{inner}limit {r.choice(['1', '2', '3', '4', '12', '1e308', '-1', '{ 1 at 0 sec step 3 at 1 sec }'])};\n"
        return text + f"{indent}end;\n", me

    def script(self) -> str:
        r = self.rng
        text, names = "", []
        top_vars = [self.fresh("g") for _ in range(r.randint(0, 2))]
        for v in top_vars:
            text += f"var {v}" + (f" = {self.expr(names, 1, time=self.chance(0.7))}" if self.chance(0.6) else "") + ";\n"
            names.append(v)
        for _ in range(r.randint(1, 2) if self.chance(0.25) else 0):
            kind = r.choice(list(CONTROLLERS))
            held, self.channels = self.channels, []  # (a controller's arguments may not read channels)
            args = [self.args(k.lower(), [], False)[1:-1] if k != "N" else ", ".join(
                self.expr([], 2, time=False) for _ in range(r.randint(1, 3))) for k in CONTROLLERS[kind]]
            if CONTROLLERS[kind].endswith("n") and self.chance(0.7):  # more of the numbers after the first
                args += [self.expr([], 2, time=self.chance(0.3)) for _ in range(r.randint(0, 9))]
            name = self.fresh("c")
            text += f"control {name} = {kind}({', '.join(args)});\n"
            self.channels = held + [f"{name}.{ch}" for ch in CHANNELS[kind]]
        scope = {"names": names, "models": [], "vars": top_vars, "in_def": False, "leaves": []}
        for _ in range(r.randint(0, 3)):
            def_text, me = self.definition(scope, "", 0)
            text += def_text
            scope["models"].append(me)
            if me[1] == 0:
                scope["leaves"].append(me[0])
        for _ in range(r.randint(1, 4)):
            text += self.statement(scope, "", 0)
        if self.chance(0.03):
            text = "\ufeff" + text
        return text


@st.composite
def valid_scripts(draw) -> str:
    """A script the grammar and the resolver accept, with every shipped type and edge numbers
    (written from a `Random` hypothesis seeds: a draw per script, not one per choice)."""
    return Writer(draw(st.randoms(use_true_random=False))).script()


TOKEN = re.compile(r"\s+|//[^\n]*|/\*.*?\*/|\"(?:[^\"\\\n]|\\.)*\"|[0-9.]+(?:[eE][-+]?[0-9]+)?|\w+|.", re.S)
STRAY = ["(", ")", "{", "}", "<", ">", ",", ";", "=", "+", "-", "*", "/", "^", "!", "&", "|", ".", "[", "]",
         "def", "end", "var", "if", "else", "for", "to", "cast", "at", "sec", "frame", "time", "limit",
         "prototype", "control", "cube", "sphere", "rotatey", "linear", "@", "\"", "/*", "1e999", "\ufeff",
         "\x00", "é", "\udc80"] + HOSTILE_NUMBERS


def tokens(text: str) -> list[str]:
    return TOKEN.findall(text)


def mutate_tokens(rng, text: str, rounds: int) -> str:
    """`rounds` token-level mutations: delete, double, swap with the next, put in a stray token."""
    toks = tokens(text)
    for _ in range(rounds):
        if not toks:
            toks = [rng.choice(STRAY)]
            continue
        i = rng.randrange(len(toks))
        kind = rng.randrange(5)
        if kind == 0:
            del toks[i]
        elif kind == 1:
            toks.insert(i, toks[i])
        elif kind == 2 and i + 1 < len(toks):
            toks[i], toks[i + 1] = toks[i + 1], toks[i]
        elif kind == 3:
            toks.insert(i, " " + rng.choice(STRAY) + " ")
        else:  # a number at the edge where a number was
            numbers = [k for k, t in enumerate(toks) if t[:1].isdigit()]
            if numbers:
                toks[rng.choice(numbers)] = rng.choice(HOSTILE_NUMBERS)
    return "".join(toks)


@st.composite
def almost_valid_scripts(draw) -> str:
    """A valid script with one to four token-level mutations."""
    text = draw(valid_scripts())
    return mutate_tokens(draw(st.randoms(use_true_random=False)), text, draw(st.integers(1, 4)))


@lru_cache(maxsize=1)
def corpus() -> tuple[str, ...]:
    """The texts of every script in examples/ and tests/corpus/ (sorted by path)."""
    paths = sorted([*ROOT.glob("examples/**/*.charli"), *ROOT.glob("tests/corpus/**/*.charli")])
    return tuple(p.read_text(encoding="utf-8") for p in paths)


def mutate_text(rng, text: str, others: tuple[str, ...], rounds: int) -> str:
    """Line, character and token mutations, and lines of another script spliced in."""
    for _ in range(rounds):
        kind = rng.randrange(7)
        lines = text.splitlines(keepends=True) or [""]
        if kind == 0:
            text = mutate_tokens(rng, text, rng.randint(1, 3))
        elif kind == 1:  # a line deleted, doubled or moved
            i = rng.randrange(len(lines))
            line = lines.pop(i)
            if rng.random() < 0.6:
                lines.insert(rng.randrange(len(lines) + 1), line)
                if rng.random() < 0.5:
                    lines.insert(i, line)
            text = "".join(lines)
        elif kind == 2:  # lines of another script spliced in
            other = rng.choice(others).splitlines(keepends=True) or [""]
            a = rng.randrange(len(other))
            piece = other[a:a + rng.randint(1, 6)]
            i = rng.randrange(len(lines) + 1)
            text = "".join(lines[:i] + piece + lines[i:])
        elif kind == 3 and text:  # characters deleted or doubled
            i = rng.randrange(len(text))
            j = min(len(text), i + rng.randint(1, 8))
            text = text[:i] + (text[i:j] * 2 if rng.random() < 0.5 else "") + text[j:]
        elif kind == 4:  # a character put in
            i = rng.randrange(len(text) + 1)
            text = text[:i] + rng.choice(STRAY + ["\n", "\t", " "]) + text[i:]
        elif kind == 5:  # every number turned up to the edge
            text = re.sub(r"\b\d+(\.\d+)?\b", lambda m: rng.choice(HOSTILE_NUMBERS) if rng.random() < 0.3
                          else m.group(0), text)
        else:  # a loop bound or a limit made huge
            text = re.sub(r"\b(to|limit)\s+(\d+)", lambda m: f"{m.group(1)} {rng.choice(['3000', '1e308', '64'])}",
                          text, count=1)
    return text


@st.composite
def mutated_corpus(draw) -> str:
    """A script of examples/ or tests/corpus/ with one to five mutations."""
    texts = corpus()
    text = draw(st.sampled_from(texts))
    return mutate_text(draw(st.randoms(use_true_random=False)), text, texts, draw(st.integers(1, 5)))


def cases() -> st.SearchStrategy[str]:
    """The campaign's mix: valid, almost valid, and mutated corpus scripts."""
    return st.one_of(valid_scripts(), almost_valid_scripts(), mutated_corpus(), mutated_corpus())
