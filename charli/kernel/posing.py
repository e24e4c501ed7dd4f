"""Posing in the viewport and cues moved on a timeline: a gesture in, a plan of edits of the description out.

A *pose* (keyframe posing, as in BBOP and Twixt) is an instance's new world matrix: a move, a rotation
about its origin, or a scale along its own axes, of an instance a primitive statement made. It is
written as the transform it adds, merged into the transforms written after the statement, which apply
in the order written (`cube(1) S R T` is T·R·S, DESIGN.md §2):

- a move folds into a last `translate` (`translatex` while it moves along x alone), else appends one;
- a rotation folds into a rotation about the same axis just before a last `translate` (or last, when
  the statement has no translation), else is inserted there; about an origin the transforms do not
  keep still it is written `translate(-o) R translate(o)`;
- a scale folds into a first `scale` or `scalexyz`, else is inserted first (it acts along the
  statement's own axes).

A number folded into changes; an interpolation becomes a cue at the current time: the cue at that time
takes the new value, or one is inserted there, governed by the function of the segment it falls in;
any other expression is offset (`i + 0.5`). The edit applies to the statement, so to every instance it
makes (a loop, a recursion): the plan says how many.

A cue's time moved on a timeline: a number is rewritten; where the time is an expression of variables
(a cue placed relative to another, the Symbolics system of thesis §2.4.1) the value of the variable it
reads changes instead, found by solving the expression for it.

Out: a `Plan` of ops. Each op names what it changes twice: as an address for the editing API
(`Kernel.apply_plan` makes the plan one undoable edit) and as a span of the text the description was
read from, so an editor can write it as a small change of that text (charli/studio).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import CharliError
from ..scene import expr as E
from ..lang.writer import fmt_number, write_expr
from ..scene.expr import InterpolatorTrack
from ..scene import description as D
from ..lang import places
from .realisation import PRIMITIVE, PUSH, TRANSFORM

EPS = 1e-9
DIGITS = 6          # numbers a pose writes are rounded to six decimals (a gesture is not more precise)
TRANSLATES = {"translate": None, "translatex": 0, "translatey": 1, "translatez": 2}
ROTATES = {"rotatex": 0, "rotatey": 1, "rotatez": 2}
SCALES = ("scale", "scalexyz")
AXES = "xyz"


# ---------------------------------------------------------------------------- the plan
@dataclass(frozen=True, slots=True)
class Address:
    """An expression of the description: argument `index` of `target` (or of its `modifier`-th modifier),
    or its `field` (a variable's initialiser, a `for`'s bound); `path` the steps to a part inside it."""

    target: Any
    index: int | None = None
    modifier: int | None = None
    field: str | None = None
    path: tuple = ()

    def root(self):
        slot = (places.argument_slot(self.target, self.index, self.modifier) if self.index is not None
                else places.expression_slot(self.target, self.field))
        return slot.get()

    def inside(self, *steps) -> "Address":
        return Address(self.target, self.index, self.modifier, self.field, (*self.path, *steps))


@dataclass(frozen=True, slots=True)
class SetExpression:
    """Replace the expression at `address` by `expr` (text: [start, end) becomes it, written)."""

    address: Address
    expr: Any
    start: int
    end: int

    def apply(self, kernel) -> None:
        a = self.address
        new = places.replace_at(a.root(), a.path, self.expr)
        if a.index is not None:
            kernel.set_argument(a.target, a.index, new, a.modifier)
        else:
            kernel.set_expression(a.target, new, a.field)

    def text_edit(self) -> tuple[int, int, str]:
        return self.start, self.end, write_expr(self.expr)

    order = 0


@dataclass(frozen=True, slots=True)
class ReplaceModifier:
    """Modifier `modifier` of a statement rewritten as `text`."""

    item: Any
    modifier: int
    text: str
    start: int
    end: int

    def apply(self, kernel) -> None:
        kernel.remove_modifier(self.item, self.modifier)
        kernel.insert_modifier(self.item, self.modifier, self.text)

    def text_edit(self) -> tuple[int, int, str]:
        return self.start, self.end, self.text

    order = 1


@dataclass(frozen=True, slots=True)
class InsertModifier:
    """`text` (transforms) inserted before modifier `modifier` of a statement; in the text at `at`,
    after a space (or before one, when it goes before what follows)."""

    item: Any
    modifier: int
    text: str
    at: int
    before: bool = False

    def apply(self, kernel) -> None:
        kernel.insert_modifier(self.item, self.modifier, self.text)

    def text_edit(self) -> tuple[int, int, str]:
        return self.at, self.at, f"{self.text} " if self.before else f" {self.text}"

    order = 2


@dataclass(frozen=True, slots=True)
class Plan:
    """What a gesture changes: the ops (in an order that applies), a label for undo, a sentence for the
    user, and how many instances the statement makes."""

    ops: tuple
    label: str
    message: str
    instances: int = 1

    def text_edits(self) -> list[tuple[int, int, str]]:
        """The ops as changes of the text the description was read from: (start, end, insert), in order."""
        edits = [op.text_edit() for op in self.ops]
        if any(s < 0 or e < s for s, e, _ in edits):
            raise CharliError("this statement was written by an edit, not read from the text: it has no "
                              "place in the text to change")
        return sorted(edits, key=lambda e: (e[0], e[1]))


# ---------------------------------------------------------------------------- where an instance stands
def statement_frame(realisation, index: int, item) -> tuple[np.ndarray, np.ndarray, list]:
    """(P, M, transforms) of primitive `index`, made by primitive statement `item`: the world matrix of
    the frame the statement stands in, the matrix of its own transforms (world = P·M), and its
    transforms in written order as (modifier index, modifier, record)."""
    if not isinstance(item, D.PrimitiveItem):
        raise CharliError("only a primitive statement can be posed (pick the object a statement draws)")
    records = realisation.records
    prims = realisation.prims
    if not 0 <= index < len(prims) or prims[index].item is not item:
        raise CharliError("that instance was not made by this statement (the scene changed): pick it again")
    seen, at = -1, -1
    for j, r in enumerate(records):
        if r.kind is PRIMITIVE:
            seen += 1
            if seen == index:
                at = j
                break
    own = []
    j = at - 1
    while j >= 0 and records[j].kind is not PUSH:
        if records[j].kind is TRANSFORM and records[j].item is item:
            own.append(records[j])
        j -= 1
    own.reverse()   # outermost first: the order of the product
    mods = [m for s in places.stages(item) for m in s.modifiers]
    written = [(g, m) for g, m in enumerate(mods) if m.category == "transform"]
    if len(written) != len(own):
        raise CharliError(f"`{item.name}`'s transforms are not all in its realisation: it cannot be posed")
    transforms = [(g, m, r) for (g, m), r in zip(written, reversed(own))]
    M = np.eye(4)
    for r in own:
        M = M @ np.asarray(r.matrix, dtype=float)
    W = np.asarray(realisation.world[index], dtype=float)
    if abs(np.linalg.det(M[:3, :3])) < 1e-12 or abs(np.linalg.det(W[:3, :3])) < 1e-12:
        raise CharliError(f"`{item.name}` is flattened here (a scale of 0): it cannot be posed")
    return W @ np.linalg.inv(M), M, transforms


@dataclass(frozen=True, slots=True)
class Instant:
    """The instant a pose keys: time (seconds), frame and frame rate."""

    time: float
    frame: int
    fps: float


# ---------------------------------------------------------------------------- a pose
def plan_pose(realisation, index: int, item, target: np.ndarray, mode: str, instant: Instant,
              instances: int = 1) -> Plan:
    """The edits that give instance `index` (of primitive statement `item`) the world matrix `target`
    by a move, rotation or scale (`mode`: "translate", "rotate", "scale")."""
    P, M, transforms = statement_frame(realisation, index, item)
    new = np.linalg.inv(P) @ np.asarray(target, dtype=float)
    if not np.isfinite(new).all():
        raise CharliError("that pose cannot be written: the statement's frame is degenerate (a scale of 0?)")
    planner = _Posing(item, transforms, instant)
    if mode == "translate":
        ops = planner.move(new[:3, 3] - M[:3, 3])
        what = "moved"
    elif mode == "rotate":
        ops = planner.rotate(_rotation(new[:3, :3] @ np.linalg.inv(M[:3, :3])), M)
        what = "rotated"
    elif mode == "scale":
        s = np.linalg.inv(M[:3, :3]) @ new[:3, :3]
        ops = planner.scale(np.diag(s))
        what = "scaled"
    else:
        raise CharliError(f"a pose is a translate, rotate or scale, not {mode!r}")
    ops = tuple(sorted(ops, key=lambda op: (op.order, -getattr(op, "modifier", 0))))
    many = f": the statement makes {instances} instances, and all of them follow" if instances > 1 else ""
    return Plan(ops, f"pose ({mode})", f"{what} `{item.name}`{many}", instances)


class _Posing:
    """The ops of one pose of one statement."""

    def __init__(self, item, transforms: list, instant: Instant) -> None:
        self.item = item
        self.transforms = transforms
        self.instant = instant

    # -- moves
    def move(self, d: np.ndarray) -> list:
        d = np.where(np.abs(d) < EPS, 0.0, d)
        if not d.any():
            return []
        last = self.transforms[-1] if self.transforms else None
        if last is not None and last[1].name in TRANSLATES:
            g, m, rec = last
            axis = TRANSLATES[m.name]
            if axis is None:
                return [op for k in range(3) if d[k] for op in self.shift(g, m, k, rec.params[k], d[k])]
            if not np.delete(d, axis).any():
                return self.shift(g, m, 0, rec.params[0], d[axis])
            parts = [_plain(d[k]) for k in range(3)]
            parts[axis] = (self.shifted_text(m.args[0], rec.params[0], d[axis]) if d[axis]
                           else write_expr(m.args[0]))
            return [ReplaceModifier(self.item, g, f"translate({', '.join(parts)})", m.start, m.end)]
        return [self.insert(len(self.transforms) and self.transforms[-1][0] + 1, _translate_text(d))]

    # -- rotations
    def rotate(self, R: np.ndarray, M: np.ndarray) -> list:
        angle, axis = _axis_angle(R)
        if abs(angle) < 1e-7:
            return []
        ts = self.transforms
        last = ts[-1] if ts else None
        origin = M[:3, 3]
        if last is not None and last[1].name in TRANSLATES:
            before = np.eye(4)
            for _, _, rec in ts[:-1]:
                before = before @ np.asarray(rec.matrix, dtype=float)
            if np.abs(before[:3, 3]).max() < 1e-9:   # the last translate carries the origin: rotate before it
                if len(ts) > 1:
                    folded = self.fold_rotation(ts[-2], angle, axis)
                    if folded is not None:
                        return folded
                return [self.insert(last[0], _rotation_text(angle, axis), before=True)]
        elif np.abs(origin).max() < 1e-9:            # no translation: rotate last
            if last is not None:
                folded = self.fold_rotation(last, angle, axis)
                if folded is not None:
                    return folded
            return [self.insert(last[0] + 1 if last else 0, _rotation_text(angle, axis))]
        o = [round(float(x), DIGITS) for x in origin]
        text = (f"{_translate_text(-np.array(o))} {_rotation_text(angle, axis)} {_translate_text(np.array(o))}")
        return [self.insert(last[0] + 1 if last else 0, text)]

    def fold_rotation(self, transform, angle: float, axis: np.ndarray) -> list | None:
        g, m, rec = transform
        if m.name in ROTATES:
            k = ROTATES[m.name]
            if abs(abs(axis[k]) - 1) < 1e-9:
                return self.shift(g, m, 0, rec.params[0], angle if axis[k] > 0 else -angle)
        elif m.name == "rotate" and len(rec.params) == 2:
            own = np.asarray(rec.params[1], dtype=float)
            n = np.linalg.norm(own)
            if n > 0 and abs(abs(float(np.dot(own / n, axis))) - 1) < 1e-9:
                return self.shift(g, m, 0, rec.params[0], angle if float(np.dot(own, axis)) > 0 else -angle)
        return None

    # -- scales
    def scale(self, s: np.ndarray) -> list:
        s = np.where(np.abs(s - 1) < EPS, 1.0, s)
        if (s == 1).all():
            return []
        if (s <= 0).any():
            raise CharliError("a pose scales by positive factors only")
        first = self.transforms[0] if self.transforms else None
        uniform = abs(s[0] - s[1]) < EPS and abs(s[1] - s[2]) < EPS
        if first is not None and first[1].name == "scale":
            g, m, rec = first
            return [op for k in range(3) if s[k] != 1 for op in self.factor(g, m, k, rec.params[k], s[k])]
        if first is not None and first[1].name == "scalexyz":
            g, m, rec = first
            if uniform:
                return self.factor(g, m, 0, rec.params[0], s[0])
            parts = ", ".join(self.factored_text(m.args[0], rec.params[0], s[k]) for k in range(3))
            return [ReplaceModifier(self.item, g, f"scale({parts})", m.start, m.end)]
        text = f"scalexyz({_plain(s[0])})" if uniform else f"scale({', '.join(_plain(x) for x in s)})"
        return [self.insert(first[0] if first else 0, text, before=first is not None)]

    # -- the changes of one argument
    def shift(self, g: int, m, k: int, now: float, delta: float) -> list:
        address = Address(self.item, k, g)
        return [_set(address, *_shifted(m.args[k], float(now), delta, self.instant))]

    def factor(self, g: int, m, k: int, now: float, f: float) -> list:
        address = Address(self.item, k, g)
        return [_set(address, *_factored(m.args[k], float(now), f, self.instant))]

    def shifted_text(self, expr, now: float, delta: float) -> str:
        steps, new, _ = _shifted(expr, float(now), delta, self.instant)
        return write_expr(places.replace_at(expr, steps, new))

    def factored_text(self, expr, now: float, f: float) -> str:
        steps, new, _ = _factored(expr, float(now), f, self.instant)
        return write_expr(places.replace_at(expr, steps, new))

    def insert(self, modifier: int, text: str, before: bool = False) -> InsertModifier:
        """Transforms inserted at modifier index `modifier` (counting over the statement's stages)."""
        mods = [m for s in places.stages(self.item) for m in s.modifiers]
        item = self.item
        if before and modifier < len(mods):
            return InsertModifier(item, modifier, text, mods[modifier].start, before=True)
        if modifier > 0:
            return InsertModifier(item, modifier, text, mods[modifier - 1].end)
        if mods:
            return InsertModifier(item, 0, text, mods[0].start, before=True)
        if item.cast is not None:
            return InsertModifier(item, 0, text, item.cast.start, before=True)
        return InsertModifier(item, 0, text, item.end)


def _set(address: Address, steps: tuple, new, old) -> SetExpression:
    return SetExpression(address.inside(*steps), new, old.start, old.end)


def _shifted(expr, now: float, delta: float, instant: Instant) -> tuple[tuple, Any, Any]:
    """(steps, new part, old part): the part of an argument a move or turn by `delta` rewrites."""
    t = type(expr)
    if t is E.Number:
        return (), _number(expr.value + delta), expr
    if t is InterpolatorTrack:
        keyed = _keyed(expr, now + delta, instant)
        if keyed is not None:
            return keyed
    if t is E.Binary and expr.op in "+-" and type(expr.right) is E.Number:
        sign = 1 if expr.op == "+" else -1
        return (("right", 0),), _number(expr.right.value + sign * delta), expr.right
    op = "+" if delta > 0 else "-"
    return (), E.Binary(op, expr, _number(abs(delta))), expr


def _factored(expr, now: float, f: float, instant: Instant) -> tuple[tuple, Any, Any]:
    """(steps, new part, old part): the part of an argument a scale by `f` rewrites."""
    t = type(expr)
    if t is E.Number:
        return (), _number(expr.value * f), expr
    if t is InterpolatorTrack:
        keyed = _keyed(expr, now * f, instant)
        if keyed is not None:
            return keyed
    if t is E.Binary and expr.op == "*" and type(expr.right) is E.Number:
        return (("right", 0),), _number(expr.right.value * f), expr.right
    return (), E.Binary("*", expr, _number(f)), expr


def _keyed(track, value: float, instant: Instant) -> tuple[tuple, Any, Any] | None:
    """A cue at the instant taking `value`: the cue there gets it, else one is inserted (None when the
    cues' times or values are not plain: the argument is offset instead)."""
    times = [cue_seconds(c, instant.fps) for c in track.cues]
    if any(t is None for t in times) or any(type(c.value) is not E.Number for c in track.cues):
        return None
    for i, (c, t) in enumerate(zip(track.cues, times)):
        same = (round(constant_value(c.time)) == instant.frame if c.unit == "frame"
                else abs(t - instant.time) <= 1e-9)
        if same:
            return (("cue", i),), _number(value), c.value
    i = sum(1 for t in times if t < instant.time)
    unit = track.cues[max(0, i - 1)].unit
    when = E.Number(float(instant.frame) if unit == "frame" else round(instant.time, DIGITS))
    cue = E.Cue(_number(value), when, unit)
    cues = [*track.cues[:i], cue, *track.cues[i:]]
    fns = list(track.fns)
    if i == 0:
        fns.insert(0, fns[0])
    elif i == len(track.cues):
        fns.append(fns[-1])
    else:
        fns.insert(i, fns[i - 1])   # the segment it falls in is split; both halves keep its function
    return (), InterpolatorTrack(cues, fns), track


# ---------------------------------------------------------------------------- cues on a timeline
def cue_seconds(cue, fps: float) -> float | None:
    """A cue's time in seconds, when it is a constant or an expression of variables (else None)."""
    v = constant_value(cue.time)
    if v is None:
        return None
    return v / fps if cue.unit == "frame" else v


def constant_value(expr, given: dict | None = None) -> float | None:
    """The value of an expression of numbers and variables (read from their initialisers, or `given`:
    variable -> value), or None when it reads anything else (a parameter, a loop variable, `time`)."""
    t = type(expr)
    if t is E.Number:
        return float(expr.value)
    if t is E.Unary and expr.op == "-":
        v = constant_value(expr.operand, given)
        return None if v is None else -v
    if t is E.Binary and expr.op in "+-*/%^":
        a, b = constant_value(expr.left, given), constant_value(expr.right, given)
        if a is None or b is None:
            return None
        try:
            v = {"+": a + b, "-": a - b, "*": a * b}.get(expr.op)
            if v is None:
                v = a / b if expr.op == "/" else math.fmod(a, b) if expr.op == "%" else a ** b
        except (ZeroDivisionError, OverflowError, ValueError):
            return None
        return v if isinstance(v, float) and math.isfinite(v) else None
    if t is E.VarRef and type(expr.binding) is D.Variable:
        var = expr.binding
        if given is not None and var in given:
            return given[var]
        return constant_value(var.init, given) if var.init is not None else None
    if t is E.BuiltinCall and not getattr(expr.builtin, "lazy", False):
        args = [constant_value(a, given) for a in expr.args]
        if any(a is None for a in args):
            return None
        try:
            v = expr.builtin.fn(*args)
        except Exception:  # noqa: BLE001  (a builtin outside its domain: not a time to show)
            return None
        return float(v) if math.isfinite(v) else None
    return None


def _variables(expr, out: list) -> list:
    """The variables an expression reads, directly or through initialisers, in the order written."""
    for sub in walk(expr):
        if type(sub) is E.VarRef and type(sub.binding) is D.Variable and sub.binding not in out:
            out.append(sub.binding)
            if sub.binding.init is not None:
                _variables(sub.binding.init, out)
    return out


def walk(expr):
    """Every node of an expression, in written order (depth first)."""
    yield expr
    for _, sub in places.children(expr):
        yield from walk(sub)


def assigned(description) -> set:
    """The variables some statement assigns (their value is not their initialiser's), by id."""
    return {id(it.target) for node in description.nodes() for it in D.walk_items(node.items)
            if type(it) is D.Assign}


def cue_handle(description, cue, fps: float) -> dict:
    """How a cue's time can be moved: "number" (its time is written as one), "variable" (its time is an
    expression of a variable, which moves it: `variable` names it), or "fixed" (neither)."""
    if type(cue.time) is E.Number:
        return {"kind": "number"}
    if cue_seconds(cue, fps) is None:
        return {"kind": "fixed"}
    var = _solvable(description, cue.time)
    return {"kind": "variable", "variable": var.name} if var is not None else {"kind": "fixed"}


def _solvable(description, expr) -> D.Variable | None:
    busy = assigned(description)
    for var in _variables(expr, []):
        if type(var.init) is E.Number and id(var) not in busy:
            return var
    return None


def plan_cue_time(description, address: Address, cue_index: int, seconds: float, fps: float) -> Plan:
    """The edit that puts cue `cue_index` of the interpolation at `address` at `seconds`: its time
    rewritten when it is a number, else the value of the variable its time reads."""
    track = places.get_at(address.root(), address.path)
    if type(track) is not InterpolatorTrack or not 0 <= cue_index < len(track.cues):
        raise CharliError("there is no such cue here")
    cue = track.cues[cue_index]
    wanted = float(round(seconds * fps)) if cue.unit == "frame" else _on_frame(seconds, fps)
    if type(cue.time) is E.Number:
        op = SetExpression(address.inside(("time", cue_index)), _number(wanted), cue.time.start, cue.time.end)
        given = None
        times = [wanted if k == cue_index else constant_value(c.time) for k, c in enumerate(track.cues)]
        message = f"cue {cue_index + 1} at {_when(wanted, cue.unit)}"
    else:
        var = _solvable(description, cue.time)
        if var is None:
            raise CharliError(f"this cue's time, `{write_expr(cue.time)}`, reads no variable that can be "
                              "moved (one with a number as its initialiser, assigned nowhere)")
        value = _solve(cue.time, var, wanted)
        op = SetExpression(Address(var, field="init"), _number(value), var.init.start, var.init.end)
        given = {var: round(value, DIGITS)}
        times = [constant_value(c.time, given) for c in track.cues]
        message = f"`{var.name}` = {fmt_number(round(value, DIGITS))}: cue {cue_index + 1} at {_when(wanted, cue.unit)}"
    secs = [None if t is None else (t / fps if c.unit == "frame" else t) for t, c in zip(times, track.cues)]
    known = [t for t in secs if t is not None]
    if any(b < a - 1e-12 for a, b in zip(known, known[1:])):
        raise CharliError("the cues would be out of order: a cue moves between its neighbours")
    return Plan((op,), "move cue", message)


def _on_frame(seconds: float, fps: float) -> float:
    """The shortest decimal of seconds that falls on the frame nearest `seconds` (1.5, not 1.500001)."""
    frame = round(seconds * fps)
    for digits in range(DIGITS + 1):
        v = round(frame / fps, digits)
        if abs(v * fps - frame) < 0.01:
            return v
    return round(frame / fps, DIGITS)


def _solve(expr, var: D.Variable, wanted: float) -> float:
    """The value of `var` for which `expr` is `wanted` (secant steps; exact for a linear expression)."""
    x0 = float(var.init.value)
    f0 = constant_value(expr, {var: x0})
    x1 = x0 + 1.0
    for _ in range(40):
        f1 = constant_value(expr, {var: x1})
        if f0 is None or f1 is None or f1 == f0:
            break
        x2 = x1 + (wanted - f1) * (x1 - x0) / (f1 - f0)
        x0, f0, x1 = x1, f1, x2
        f = constant_value(expr, {var: x1})
        if f is not None and abs(f - wanted) <= 1e-9 * max(1.0, abs(wanted)):
            return x1
    raise CharliError(f"no value of `{var.name}` puts this cue there")


def _when(v: float, unit: str) -> str:
    return f"frame {fmt_number(v)}" if unit == "frame" else f"{fmt_number(v)} sec"


# ---------------------------------------------------------------------------- finding an interpolation
def track_at(description, item, offset: int) -> tuple[InterpolatorTrack, Address] | None:
    """The innermost interpolation whose text holds `offset`, in a statement's expressions or in a
    variable's initialiser (`item` the statement around the offset, or None), with its address."""
    best = None
    for root, address in _roots(description, item):
        for steps, sub in _descend(root, ()):
            if type(sub) is InterpolatorTrack and sub.start <= offset <= sub.end:
                if best is None or sub.end - sub.start < best[0].end - best[0].start:
                    best = (sub, address.inside(*steps))
    return best


def _roots(description, item):
    for node in description.nodes():
        for v in node.variables:
            if v.init is not None:
                yield v.init, Address(v, field="init")
    if item is None:
        return
    base = item.item if type(item) is D.Prototype else item
    for i, a in enumerate(getattr(base, "args", None) or ()):
        yield a, Address(item, i)
    if isinstance(base, (D.Instance, D.PrimitiveItem)):
        for g, m in enumerate(m for s in places.stages(base) for m in s.modifiers):
            for i, a in enumerate(m.args or ()):
                yield a, Address(item, i, g)
    t = type(item)
    if t is D.Assign:
        yield item.value, Address(item, field="value")
    elif t is D.If:
        yield item.condition, Address(item, field="condition")
    elif t is D.For:
        yield item.first, Address(item, field="first")
        yield item.last, Address(item, field="last")


def _descend(expr, steps: tuple):
    yield steps, expr
    for step, sub in places.children(expr):
        yield from _descend(sub, (*steps, step))


def cues_of(description, track: InterpolatorTrack, fps: float) -> list[dict]:
    """The cues of an interpolation for a timeline: time (seconds, None when not constant), unit, and
    how it can be moved (`cue_handle`)."""
    return [{"index": i, "time": cue_seconds(c, fps), "unit": c.unit, **cue_handle(description, c, fps)}
            for i, c in enumerate(track.cues)]


# ---------------------------------------------------------------------------- writing numbers
def _number(v: float) -> E.Number:
    v = round(float(v), DIGITS)
    return E.Number(0.0 if v == 0 else v)


def _plain(v: float) -> str:
    return fmt_number(_number(v).value)


def _translate_text(d: np.ndarray) -> str:
    nz = [k for k in range(3) if abs(d[k]) >= EPS]
    if len(nz) == 1:
        return f"translate{AXES[nz[0]]}({_plain(d[nz[0]])})"
    return f"translate({', '.join(_plain(x) for x in d)})"


def _rotation(A: np.ndarray) -> np.ndarray:
    """The rotation nearest a 3x3 matrix (its polar factor)."""
    U, _, Vt = np.linalg.svd(A)
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


def _axis_angle(R: np.ndarray) -> tuple[float, np.ndarray]:
    """(degrees, unit axis) of a rotation, counter-clockwise looking down the axis towards the origin."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    angle = math.acos(c)
    if angle < 1e-9:
        return 0.0, np.array([0.0, 1.0, 0.0])
    if abs(angle - math.pi) < 1e-6:
        k = int(np.argmax(np.diag(R)))
        axis = np.zeros(3)
        axis[k] = math.sqrt(max(0.0, (R[k, k] + 1) / 2))
        for j in range(3):
            if j != k:
                axis[j] = R[k, j] / (2 * axis[k])
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * math.sin(angle))
    axis /= np.linalg.norm(axis)
    snapped = np.where(np.abs(axis) < 1e-9, 0.0, axis)
    k = int(np.argmax(np.abs(snapped)))
    if abs(abs(snapped[k]) - 1) < 1e-9:      # about a coordinate axis: written with a positive axis
        angle = math.copysign(angle, snapped[k])
        snapped = np.zeros(3)
        snapped[k] = 1.0
    return math.degrees(angle), snapped


def _rotation_text(angle: float, axis: np.ndarray) -> str:
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1) < 1e-9:
        return f"rotate{AXES[k]}({_plain(angle if axis[k] > 0 else -angle)})"
    return f"rotate({_plain(angle)}, <{', '.join(_plain(a) for a in axis)}>)"


__all__ = ["Plan", "Address", "SetExpression", "ReplaceModifier", "InsertModifier", "Instant", "plan_pose",
           "plan_cue_time", "track_at", "cues_of", "constant_value", "statement_frame"]
