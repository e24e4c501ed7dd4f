"""The spans of a scene description in the order of the text: a description in, its spans moved after
an edit of the text out (`Kernel.update_source`).

Every object of a description that has a span (statements, modifiers, casts, declarations, expression
nodes, cues) is listed once, sorted by where it starts, with the starts in an array beside: the spans
after an edit are then a suffix of the list, found by binary search and moved by a loop over it, not
by a walk of the description. The statements whose compiled code holds their spans (`holds`, a
predicate the kernel gives) are listed apart, so that the ones an edit moves can be compiled again.

The list is made once, from the description, and kept in step with it by `splice`: the objects of the
statements a re-parse replaced are taken out, those of the new statements put in. Objects the editing
API makes have no span (-1) and are not listed; those it drops stay listed until a re-parse replaces
their statement (moving a span nobody reads is harmless).
"""

from __future__ import annotations

from bisect import bisect_left
from typing import Callable

import numpy as np

from ..scene.expr import ControllerTrack, InterpolatorTrack, ValuatorTrack
from ..scene import description as D
from ..scene import expr as E

__all__ = ["SpanIndex"]


class SpanIndex:
    """The spans of one description, in order; `holds(item)` tells a statement whose compiled code
    holds its spans."""

    def __init__(self, description: D.Description, holds: Callable[[object], bool]) -> None:
        self.description = description
        self.holds = holds
        objects: list = []
        holders: list = []
        root = description.root
        for node in description.nodes():
            if node is not root:
                objects.append(node)
                objects.extend(node.params)
            for v in node.variables:
                objects.append(v)
                if v.init is not None:
                    _expr(v.init, objects)
            for c in node.controls:
                objects.append(c)
                for a in c.args:
                    _expr(a, objects)
            if node.limit is not None:
                _expr(node.limit, objects)
                holders.append((node.limit.start, node, None))
            if any(v.init is not None and holds(v.init) for v in node.variables):
                holders.append((node.variables[0].start, node, None))
            for it in node.items:
                _item(it, objects)
                if holds(it):
                    holders.append((it.start, node, it))
        objects = [o for o in objects if o.start >= 0]
        objects.sort(key=_start)
        self.objects = objects
        self.starts = np.fromiter((o.start for o in objects), np.int64, len(objects))
        holders.sort(key=lambda h: h[0])
        self.holders = [(n, it) for _, n, it in holders]
        self.holder_starts = np.array([h[0] for h in holders], dtype=np.int64)

    def held_after(self, boundary: int) -> list:
        """(node, item) of each statement from `boundary` on whose compiled code holds its spans, and
        (node, None) of each definition whose limit or initialisers do."""
        return self.holders[int(np.searchsorted(self.holder_starts, boundary)):]

    def splice(self, lo: int, hi: int, delta: int, node: D.Node, items: list) -> None:
        """The statements that stood in [lo, hi) of the old text are replaced by `items` (spans in the
        new text): their objects taken out, every span from `hi` on moved by `delta`, theirs put in."""
        a = bisect_left(self.starts, lo)
        b = bisect_left(self.starts, hi)
        moved = self.objects[b:]
        if delta:
            for o in moved:
                o.start += delta
                if type(o) is not E.Number:
                    o.end += delta
        new: list = []
        for it in items:
            _item(it, new)
        new = sorted((o for o in new if o.start >= 0), key=_start)
        self.objects[a:] = new + moved
        self.starts = np.concatenate([self.starts[:a], np.fromiter((o.start for o in new), np.int64, len(new)),
                                      self.starts[b:] + delta])
        self.description.root.end += delta
        ha = int(np.searchsorted(self.holder_starts, lo))
        hb = int(np.searchsorted(self.holder_starts, hi))
        held = [(it.start, node, it) for it in items if self.holds(it)]
        self.holders[ha:hb] = [(n, it) for _, n, it in held]
        self.holder_starts = np.concatenate([self.holder_starts[:ha], np.array([h[0] for h in held], dtype=np.int64),
                                             self.holder_starts[hb:] + delta])


def _start(o) -> int:
    return o.start


def _item(it, out: list) -> None:
    out.append(it)
    t = type(it)
    if t is D.PrimitiveItem or t is D.Instance:
        for a in it.args or ():
            _expr(a, out)
        for m in it.modifiers:
            _modifier(m, out)
        c = it.cast
        while c is not None:
            out.append(c)
            for m in c.modifiers:
                _modifier(m, out)
            c = c.next
    elif t is D.TransformItem or t is D.AttributeItem:
        for a in it.args or ():
            _expr(a, out)
    elif t is D.Assign:
        _expr(it.value, out)
    elif t is D.If:
        _expr(it.condition, out)
        for x in it.then:
            _item(x, out)
        for x in it.orelse or ():
            _item(x, out)
    elif t is D.For:
        out.append(it.var)
        _expr(it.first, out)
        _expr(it.last, out)
        for x in it.body:
            _item(x, out)
    elif t is D.Prototype:
        _item(it.item, out)


def _modifier(m: D.Modifier, out: list) -> None:
    out.append(m)
    for a in m.args or ():
        _expr(a, out)


def _expr(e, out: list) -> None:
    """Every node of an expression with a span (a function's own span is its first use's, not moved:
    see the resolver)."""
    if type(e) is E.Number:
        out.append(e)
        return
    stack = [e]
    while stack:
        x = stack.pop()
        out.append(x)
        t = type(x)
        if t is E.Number or t is ValuatorTrack or t is E.String or t is E.Pseudo or t is E.VarRef:
            continue
        if t is E.Binary:
            stack += (x.left, x.right)
        elif t is E.Unary:
            stack.append(x.operand)
        elif t is E.Point:
            stack += (x.x, x.y, x.z)
        elif t is E.BuiltinCall:
            stack += x.args
        elif t is E.ModelValue:
            stack += x.args or ()
        elif t is ControllerTrack:
            if x.index is not None:
                stack.append(x.index)
        elif t is InterpolatorTrack:
            for c in x.cues:
                out.append(c)
                stack += (c.value, c.time)
            for f in x.fns:
                stack += f.args
