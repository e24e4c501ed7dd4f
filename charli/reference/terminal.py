"""The reference in a terminal: entries in, Rich renderables out (`charli doc`, `charli doc NAME`)."""

from __future__ import annotations

from rich.console import Group
from rich.markdown import Markdown
from rich.panel import Panel
from rich.syntax import Syntax
from rich.table import Table
from rich.text import Text

from .entries import CATEGORIES, PLURAL, Entry
from .markdown import prose


def listing(all_entries: list[Entry]) -> Group:
    """Every entry, a table per category: name, signature, summary."""
    tables = []
    for category in CATEGORIES:
        es = [e for e in all_entries if e.category == category]
        if not es:
            continue
        t = Table(title=PLURAL[category].capitalize(), title_justify="left", show_header=False, box=None,
                  padding=(0, 2, 0, 0), expand=False)
        t.add_column("signature", style="bold cyan", no_wrap=True)
        t.add_column("summary")
        for e in es:
            t.add_row(e.signature, e.summary)
        tables += [t, Text("")]
    return Group(*tables)


def entry(e: Entry) -> Panel:
    """One entry: signature, summary, parameters, description, facts and the example."""
    parts: list = [Text(e.signature, style="bold cyan"), Text(e.summary)]
    if e.params:
        t = Table(show_edge=False, header_style="bold", pad_edge=False)
        for col in ("parameter", "kind", "default", "unit", "range"):
            t.add_column(col)
        for p in e.params:
            t.add_row(f"{p.name}..." if p.variadic else p.name, p.kind, p.default, p.unit, p.range)
        parts += [Text(""), t]
    if e.description:
        parts += [Text(""), Markdown(prose(e.description))]   # `<c>` is text, not an HTML tag
    facts = list(e.notes)
    if e.aliases:
        facts.append("Also written " + ", ".join(e.aliases) + ".")
    if e.thesis:
        facts.append(f"Thesis {e.thesis}.")
    if e.origin != "charli":
        facts.append(f"Registered by the plug-in {e.origin}.")
    if facts:
        parts += [Text(""), Text(" ".join(facts).replace("`", ""), style="dim")]
    if e.example:
        parts += [Text(""), Text("Example", style="bold"),
                  Syntax(e.example, "text", theme="ansi_light", background_color="default", word_wrap=True)]
    return Panel(Group(*parts), title=f"[bold]{e.name}[/] [dim]{e.category}[/]", title_align="left",
                 expand=False)
