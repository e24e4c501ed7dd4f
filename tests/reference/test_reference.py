"""The language reference is made from the registries: complete, with examples that run, plug-ins included."""

import os
import textwrap

import pytest
from click.testing import CliRunner

import charli
from charli.cli import main
from charli.reference import ASSETS, CATEGORIES, entries, lookup
from charli.reference.markdown import pages
from helpers import install_plugin

ENTRIES = entries(charli.Registry.default())


def test_every_registered_name_has_an_entry():
    reg = charli.Registry.default()
    names = {(e.category, e.name) for e in ENTRIES}
    for table, category in ((reg.primitives, "primitive"), (reg.transforms, "transform"),
                            (reg.attributes, "attribute"), (reg.operations, "operation"),
                            (reg.interpolations, "interpolation"), (reg.controllers, "controller"),
                            (reg.builtins, "builtin")):
        for name, obj in table.items():
            primary = getattr(obj, "name", name)
            assert (category, primary) in names, (category, name)
    for conv in reg.conversions:
        assert ("conversion", f"{conv.source} to {conv.target}") in names
    assert {e.name for e in ENTRIES if e.category == "pseudo-variable"} == {"time", "frame", "limit"}
    assert {e.category for e in ENTRIES} == set(CATEGORIES)


@pytest.mark.parametrize("entry", ENTRIES, ids=lambda e: f"{e.category}:{e.name}")
def test_entry_is_documented_and_its_example_runs(entry):
    assert entry.summary and entry.summary[0].isupper() and entry.summary.endswith((".", ")"))
    assert entry.signature.startswith(entry.name.split(" ")[0])
    assert entry.example
    used = f"cast to {entry.name.split(' to ')[1]}" if entry.category == "conversion" else entry.name
    assert used in entry.example, "the example uses what it documents"
    k = charli.loads(entry.example, filename=os.path.join(ASSETS, "example.charli"))
    for frame in (0, 12):
        r = k.goto_frame(frame)
        assert len(list(r)) > 0


def test_signatures_carry_parameter_names_defaults_and_units():
    cube, = lookup(ENTRIES, "cube")
    assert cube.signature == "cube(size=1)"
    assert (cube.params[0].unit, cube.params[0].range) == ("scene units", "at least 0")
    colour, = lookup(ENTRIES, "color")  # an alias finds its entry
    assert colour.name == "colour" and colour.aliases == ("color",)
    decay, = lookup(ENTRIES, "decay")
    assert decay.params[0].range == '"bell" | "linear" | "constant"'
    tcb, = lookup(ENTRIES, "tcb")
    assert tcb.signature == "tcb(tension=0, continuity=0, bias=0)" and tcb.thesis == "§4.2"
    clamp, = lookup(ENTRIES, "clamp")
    assert clamp.signature == "clamp(x, lo, hi)"
    assert {e.category for e in lookup(ENTRIES, "noise")} == {"builtin", "interpolation"}


def test_markdown_pages_hold_every_entry_and_escape_angle_brackets():
    site = pages(ENTRIES)
    assert "reference/index.md" in site
    for e in ENTRIES:
        assert any(f"\n## {e.name}\n\n`{e.signature}`" in text for text in site.values()), e.name
    line = site["reference/primitives.md"].split("## line\n")[1].split("## ")[0]
    assert "&lt;a&gt;" in line and "<a>" not in line.replace("`line(<a>", "")


def test_charli_doc_lists_and_prints_entries():
    runner = CliRunner()
    listing = runner.invoke(main, ["doc"])
    assert listing.exit_code == 0
    for e in ENTRIES:
        assert e.signature.split("(")[0] in listing.output
    one = runner.invoke(main, ["doc", "blob"])
    assert one.exit_code == 0 and "blob(c=<0, 0, 0>, radius=1, strength=1)" in one.output
    assert "Wyvill" in one.output and "Example" in one.output
    assert "blob(<c>, radius, strength):" in one.output   # angle brackets are text, not markup
    cast = runner.invoke(main, ["doc", "grid", "to", "mesh"])
    assert cast.exit_code == 0 and "grid cast to mesh" in cast.output
    bad = runner.invoke(main, ["doc", "cubee"])
    assert bad.exit_code == 1 and "did you mean `cube`?" in bad.output


PLUGIN = '''
"""A plug-in type, registered through the charli.plugins entry point group."""
import numpy as np
from charli.types.base import Geometry, Param, Primitive


class Star(Primitive):
    """A flat star of points around the Y axis.

    star(points, r): how many points and the outer radius.
    """

    name = "star"
    thesis = ""
    example = "star(5, 2) colour(1, 0.8, 0);"
    params = (Param("points", default=5.0, low=3.0), Param("r", default=1.0, low=0.0, unit="scene units"))

    def build(self, args, settings):
        n, r = int(args[0]), args[1]
        a = np.arange(2 * n) * np.pi / n
        rad = np.where(np.arange(2 * n) % 2 == 0, r, r / 2)
        v = np.stack([rad * np.cos(a), np.zeros(2 * n), -rad * np.sin(a)], axis=1)
        v.flags.writeable = False
        return Geometry(v, faces=(tuple(range(2 * n)),))


def register(registry):
    registry.register(Star)
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """An installed distribution with a charli.plugins entry point, found on sys.path like any other."""
    install_plugin(tmp_path, "star", PLUGIN, "register")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_a_plugin_documents_itself(plugin):
    found = entries(charli.Registry.default())
    star, = lookup(found, "star")
    assert (star.category, star.signature, star.origin) == ("primitive", "star(points=5, r=1)", "charli_star")
    assert star.summary == "A flat star of points around the Y axis."
    assert "\n## star\n" in pages(found)["reference/primitives.md"]
    charli.loads(star.example).goto_frame(0)
    out = CliRunner().invoke(main, ["doc", "star"])
    assert out.exit_code == 0 and "Registered by the plug-in charli_star" in " ".join(out.output.split())
