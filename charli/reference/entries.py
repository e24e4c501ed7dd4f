"""The language reference's entries: a registry in, one `Entry` per name a script can use out.

Every entry is read from what the registry holds — a type class's `params`,
docstring, `thesis` and `example`; a `Builtin`'s or `Conversion`'s fields —
so the reference cannot drift from the language: a type registered by a
plug-in (`charli.plugins`) appears like a shipped one. Only the
pseudo-variables (`time`, `frame`, `limit`), which belong to the grammar
rather than to a registry, are written here.
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass

from ..kernel.registry import Registry
from ..types.base import REQUIRED, Param

CATEGORIES = ("primitive", "transform", "attribute", "operation", "conversion", "interpolation", "controller",
              "builtin", "pseudo-variable")
"""The kinds of entry, in the order the reference presents them."""

PLURAL = {"primitive": "primitives", "transform": "transforms", "attribute": "attributes",
          "operation": "operations", "conversion": "conversions", "interpolation": "interpolation functions",
          "controller": "controllers", "builtin": "builtins", "pseudo-variable": "pseudo-variables"}


@dataclass(frozen=True, slots=True)
class ParamDoc:
    """One parameter as the reference shows it."""

    name: str
    kind: str           # number, point, string, model
    default: str        # the default as written in Charli, "" when required
    unit: str
    range: str          # "0 to 1", "at least 0", "" when open; or the accepted strings
    variadic: bool = False


@dataclass(frozen=True, slots=True)
class Entry:
    """One name of the language: what it is, how it is called, what it does, and an example."""

    name: str
    category: str
    signature: str
    params: tuple[ParamDoc, ...]
    summary: str            # one sentence
    description: str        # the rest of the documentation, plain text paragraphs
    example: str            # a script using it (run by the tests)
    thesis: str = ""        # the thesis section it comes from ("§3.3"), "" when none
    aliases: tuple[str, ...] = ()
    origin: str = "charli"  # the package that registered it (a plug-in's name otherwise)
    notes: tuple[str, ...] = ()  # facts from the registry: channels, what an operation applies to, ...

    @property
    def anchor(self) -> str:
        """The entry's id on its reference page."""
        return re.sub(r"[^a-z0-9]+", "-", self.name.lower()).strip("-")


# -- reading documentation ------------------------------------------------------------------
def _number(x: float) -> str:
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


def _written(value) -> str:
    """A default value as it would be written in Charli."""
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple):
        return "<" + ", ".join(_number(v) for v in value) + ">"
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, (int, float)):
        return _number(value)
    return repr(value)


def param_doc(p: Param) -> ParamDoc:
    if p.choices:
        span = " | ".join(f'"{c}"' for c in p.choices)
    elif p.low is not None and p.high is not None:
        span = f"{_number(p.low)} to {_number(p.high)}"
    elif p.low is not None:
        span = f"at least {_number(p.low)}"
    elif p.high is not None:
        span = f"at most {_number(p.high)}"
    else:
        span = ""
    if p.variadic and p.minimum:
        span = (span + "; " if span else "") + f"{p.minimum} or more"
    default = "" if p.default is REQUIRED or p.variadic else _written(p.default)
    return ParamDoc(p.name, p.kind, default, p.unit, span, p.variadic)


def signature(name: str, params: tuple[ParamDoc, ...], bare: bool = False) -> str:
    """`cube(size=1)`; `linear` for a function without parameters when `bare`."""
    if not params and bare:
        return name
    parts = [f"{p.name}..." if p.variadic else f"{p.name}={p.default}" if p.default else p.name for p in params]
    return f"{name}({', '.join(parts)})"


def split_doc(doc: str, name: str = "") -> tuple[str, str]:
    """(one-sentence summary, the rest) of a docstring.

    A leading `name:` or `name(args):` (the style of builtins and interpolation
    functions) is dropped from the summary, since the signature says it.
    """
    text = inspect.cleandoc(doc or "")
    if not text:
        return "", ""
    first, _, rest = text.partition("\n\n")
    first = " ".join(first.split())
    if name:
        first = re.sub(rf"^{re.escape(name)}(\([^)]*\))?\s*:\s*", "", first)
    if first and first[0].islower():
        first = first[0].upper() + first[1:]
    # one sentence: the first one; what follows it joins the description
    m = re.match(r"(.+?[.!?])\s+(?=[A-Z`(\"])", first)
    if m:
        rest = (first[m.end():] + ("\n\n" + rest if rest else "")).strip()
        first = m.group(1)
    return first, rest.strip()


def _origin(obj) -> str:
    module = getattr(obj, "__module__", "") or ""
    top = module.split(".")[0]
    return top or "charli"


# -- the entries, category by category -----------------------------------------------------
def _type_entry(obj, category: str) -> Entry:
    cls = obj if isinstance(obj, type) else type(obj)
    params = tuple(param_doc(p) for p in cls.params)
    summary, description = split_doc(cls.__doc__ or "", cls.name)
    notes: list[str] = []
    if category == "primitive":
        role = getattr(cls, "role", "surface")
        notes.append({"surface": "A surface.", "line": "A line primitive.", "camera": "A camera.",
                      "light": "A light."}.get(role, f"Role: {role}."))
        if any(p.kind == "model" for p in cls.params):
            notes.append("Consumes models: pass a model (with its arguments) where the signature says model.")
    elif category == "operation":
        notes.append(f"Applies to a {cls.applies_to}: write it after a `{cls.applies_to}` or a "
                     f"`cast to {cls.applies_to}`.")
    elif category == "attribute":
        notes.append(f"Sets the `{cls.key}` attribute slot.")
    elif category == "controller":
        channels = ", ".join(f"`{c}[i]`" if indexed else f"`{c}`" for c, indexed in cls.channels.items())
        notes.append(f"Channels: {channels}.")
    return Entry(cls.name, category, signature(cls.name, params, bare=category == "interpolation"), params,
                 summary, description, inspect.cleandoc(cls.example) if cls.example else "",
                 cls.thesis, tuple(getattr(cls, "aliases", ())), _origin(cls), tuple(notes))


def _builtin_entry(b) -> Entry:
    first = inspect.cleandoc(b.doc or "").split("\n", 1)[0]
    m = re.match(rf"{re.escape(b.name)}\(([^)]*)\)", first)
    if m:
        names = [a.strip() for a in m.group(1).split(",") if a.strip()]
    else:
        names = [f"x{i + 1}" for i in range(b.min_args)]
    params = tuple(ParamDoc(n.rstrip(".").strip() or "...", "number", "", "", "", n.endswith("..."))
                   for n in names)
    sig = f"{b.name}({', '.join(names)})"
    summary, description = split_doc(b.doc, b.name)
    most = "any number of" if b.max_args > 64 else str(b.max_args)
    count = (f"Takes {b.min_args} argument{'s' if b.min_args != 1 else ''}." if b.min_args == b.max_args
             else f"Takes {b.min_args} to {most} arguments.")
    return Entry(b.name, "builtin", sig, params, summary, description, b.example.strip(), b.thesis,
                 (), _origin(b.fn), (count,))


def sample_statement(registry: Registry, type_name: str, _seen: frozenset = frozenset()) -> str | None:
    """A statement making a primitive of this type from made-up arguments, or through a cast to it.

    For examples the reference makes itself (a conversion without an example of its own): numbers
    are 1 (or the parameter's low bound), points the corners of a unit square, strings the first
    accepted choice; a type that needs a file is reached by casting another type into it.
    """
    ptype = registry.primitives.get(type_name)
    corners = ("<0, 0, 0>", "<1, 0, 0>", "<1, 0, 1>", "<0, 0, 1>")
    if ptype is not None:
        args: list[str] = []
        points = 0
        ok = True
        for p in ptype.params:
            if not p.required and not p.variadic:
                break
            if p.kind == "number":
                args.append(_number(p.low if p.low is not None and p.low > 1 else 1))
            elif p.kind == "point":
                for _ in range(max(p.minimum, 1) if p.variadic else 1):
                    args.append(corners[points % 4])
                    points += 1
            elif p.kind == "string" and p.choices:
                args.append(f'"{p.choices[0]}"')
            else:
                ok = False
                break
        if ok:
            return type_name + (f"({', '.join(args)})" if args else "")
    for conv in registry.conversions:  # reached by a cast from something that can be made
        if conv.target == type_name and conv.source not in _seen and conv.source != type_name:
            made = sample_statement(registry, conv.source, _seen | {type_name})
            if made is not None:
                return f"{made} cast to {type_name}"
    return None


def _conversion_entry(registry: Registry, conv) -> Entry:
    doc = conv.doc or (conv.convert.__doc__ or "")
    summary, description = split_doc(doc)
    example = conv.example.strip()
    if not example:
        made = sample_statement(registry, conv.source)
        example = f"{made} cast to {conv.target};" if made else ""
    name = f"{conv.source} to {conv.target}"
    notes = (f"Written `... cast to {conv.target}` after a `{conv.source}`, or after a model whose primitives "
             f"are `{conv.source}`s; cost {_number(conv.cost)} in the search for a chain of casts.",)
    return Entry(name, "conversion", f"{conv.source} cast to {conv.target}", (), summary, description,
                 example, conv.thesis, (), _origin(conv.convert), notes)


PSEUDO_VARIABLES: tuple[Entry, ...] = (
    Entry("time", "pseudo-variable", "time", (), "The animation time of the instant being realised, in seconds.",
          "Frame n is at time n / fps (the kernel's frame rate, 24 by default). An expression that reads "
          "`time` varies, so what depends on it is re-evaluated at every instant.",
          "cube(1) rotatey(time * 90);", "§3.4.2"),
    Entry("frame", "pseudo-variable", "frame", (), "The number of the frame being realised, from 0.",
          "`frame` is also the keyword of a cue given in frames: `{0 at frame 0 linear 1 at frame 48}`.",
          "for i = 1 to 10 cube(0.5) translatex(i) translatey(max(0, frame - 4 * i) / 10); end;", "§3.4.2"),
    Entry("limit", "pseudo-variable", "limit", (),
          "The recursion counter of the definition being traversed: 0 at its deepest level.",
          "A definition's counter starts at its `limit` (1 when it has none) and is decremented on entering "
          "an instance, which is refused at 0, so `if (limit = 0)` finds the leaves of a recursive model. "
          "Outside a definition `limit` has no value.",
          "def tree\n    cube(1) scale(0.1, 1, 0.1) translatey(0.5);\n    if (limit = 0) sphere(0.2) "
          "translatey(1); end;\n    tree scalexyz(0.7) rotatez(30) translatey(1);\n    tree scalexyz(0.7) "
          "rotatez(-30) translatey(1);\n    limit 4;\nend;\ntree;", "§3.3"),
)


def entries(registry: Registry | None = None) -> list[Entry]:
    """Every entry of the language a registry knows, category by category, names in registry order."""
    reg = registry if registry is not None else Registry.default()
    out: list[Entry] = []
    for table, category in ((reg.primitives, "primitive"), (reg.transforms, "transform"),
                            (reg.attributes, "attribute"), (reg.operations, "operation")):
        seen: set[int] = set()
        for obj in table.values():
            if id(obj) not in seen:  # aliases name the same object
                seen.add(id(obj))
                out.append(_type_entry(obj, category))
    out.extend(_conversion_entry(reg, c) for c in reg.conversions)
    out.extend(_type_entry(fn, "interpolation") for fn in reg.interpolations.values())
    out.extend(_type_entry(cls, "controller") for cls in reg.controllers.values())
    out.extend(_builtin_entry(b) for b in reg.builtins.values())
    out.extend(PSEUDO_VARIABLES)
    return out


def lookup(all_entries: list[Entry], name: str) -> list[Entry]:
    """The entries called `name` (or having it as an alias): `noise` is a builtin and an interpolation."""
    key = " ".join(name.split()).lower()
    return [e for e in all_entries if e.name.lower() == key or key in e.aliases]
