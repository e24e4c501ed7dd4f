"""The reference as Markdown pages: entries in, `{path: text}` for the docs site out.

One page per category (`reference/primitives.md`, ...) and an index
(`reference/index.md`); each entry is a section headed by its name, so a
link to `reference/primitives.md#cube` finds it. The docs site adds these
pages at build time (`docs/hooks.py`), so they are never stale files.
"""

from __future__ import annotations

import re

from .entries import CATEGORIES, PLURAL, Entry

INTRO = {
    "primitive": "Primitives make geometry (or a camera or light) in a body: `cube(1);`. Transforms, "
                 "attributes and operations may follow them, and `cast to` converts them.",
    "transform": "A transform written after a statement applies to it, in the order written; a bare "
                 "transform statement applies to the rest of the body.",
    "attribute": "An attribute written after a statement applies to it alone; a bare attribute statement "
                 "sets the attribute for the rest of the body.",
    "operation": "Operations change a primitive of the type they apply to, in the order written, after "
                 "the primitive or after a `cast to` that type.",
    "conversion": "Conversions are what `cast to` uses; the kernel finds a chain of them when there is no "
                  "direct one, and casts what a renderer does not accept.",
    "interpolation": "An interpolation function governs the segment of a `{ v at t ... }` track that ends "
                     "at the cue after it: `{ 0 at 0 sec ease 90 at 2 sec }`.",
    "controller": "A controller is declared at the top of a script, `control name = kind(args);`, and "
                  "its channels are read as `name.channel` or `name.channel[i]` wherever a number goes.",
    "builtin": "Builtins are functions of numbers, callable in any expression. Angles are in degrees.",
    "pseudo-variable": "Pseudo-variables are names the kernel gives a value while it traverses.",
}


def page_name(category: str) -> str:
    return PLURAL[category].replace(" ", "-") + ".md"


def prose(text: str) -> str:
    """Documentation text for Markdown: `<` and `>` outside code spans escaped (`line(<a>, <b>)`
    is not HTML)."""
    parts = re.split(r"(`[^`]*`)", text)
    return "".join(p if p.startswith("`") else p.replace("<", "&lt;").replace(">", "&gt;") for p in parts)


def _cell(text: str) -> str:
    return text.replace("|", "\\|") if text else ""


def entry_markdown(e: Entry, level: int = 2) -> str:
    out = [f"{'#' * level} {e.name}", "", f"`{e.signature}`", "", prose(e.summary), ""]
    if e.params:
        out += ["| parameter | kind | default | unit | range |", "| --- | --- | --- | --- | --- |"]
        for p in e.params:
            name = f"{p.name}..." if p.variadic else p.name
            out.append(f"| `{name}` | {p.kind} | {_cell(p.default and f'`{p.default}`')} | {_cell(p.unit)} "
                       f"| {_cell(p.range)} |")
        out.append("")
    if e.description:
        out += [prose(e.description), ""]
    facts = list(e.notes)
    if e.aliases:
        facts.append("Also written " + ", ".join(f"`{a}`" for a in e.aliases) + ".")
    if e.thesis:
        facts.append(f"Thesis {e.thesis}.")
    if e.origin != "charli":
        facts.append(f"Registered by the plug-in `{e.origin}`.")
    if facts:
        out += [" ".join(facts), ""]
    if e.example:
        out += ["```charli", e.example, "```", ""]
    return "\n".join(out)


def pages(all_entries: list[Entry]) -> dict[str, str]:
    """The reference pages, keyed by their path under the docs folder."""
    by_category: dict[str, list[Entry]] = {c: [] for c in CATEGORIES}
    for e in all_entries:
        by_category.setdefault(e.category, []).append(e)
    out: dict[str, str] = {}
    index = ["# Language reference", "",
             "Every name a Charli script can use, made from the kernel's registries (so it lists the "
             "types of installed plug-ins too). `charli doc` prints the same in a terminal, and "
             "`charli doc NAME` one entry. The grammar and the semantics are in "
             "[the language chapter](../language.md).", ""]
    for category, es in by_category.items():
        if not es:
            continue
        page = page_name(category)
        title = PLURAL[category].capitalize()
        index += [f"## [{title}]({page})", "", "| name | signature | what it does |", "| --- | --- | --- |"]
        index += [f"| [{e.name}]({page}#{e.anchor}) | `{_cell(e.signature)}` | {_cell(prose(e.summary))} |" for e in es]
        index.append("")
        text = [f"# {title}", "", INTRO.get(category, ""), ""]
        text += [entry_markdown(e) for e in es]
        out[f"reference/{page}"] = "\n".join(text)
    out["reference/index.md"] = "\n".join(index)
    return out
