"""Renderers are found by name: the shipped ones through `charli.render.base.RENDERERS`, a plug-in's
through the registry (`charli.plugins`), like every other registered type."""

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.render import renderer_for
from charli.render.base import RENDERERS
from charli.render.svg import SVGRenderer
from helpers import SKETCH_PLUGIN, install_plugin

@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """An installed distribution whose charli.plugins entry point lists a renderer class."""
    install_plugin(tmp_path, "sketch", SKETCH_PLUGIN, "ENTRIES")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_the_shipped_renderers_are_a_table_of_their_classes():
    assert list(RENDERERS) == ["gl", "svg", "pov", "mitsuba"]
    r = renderer_for("svg", size=(40, 30))
    assert isinstance(r, SVGRenderer) and r.name == "svg" and r.size == (40, 30)


def test_a_renderer_registered_on_a_registry_is_found_by_name():
    class Outline(SVGRenderer):
        name = "outline"

    registry = charli.Registry.default(plugins=False)
    assert registry.register(Outline) is Outline and registry.renderers == {"outline": Outline}
    k = charli.loads("cube(1);")
    r = renderer_for("outline", registry, size=(40, 30))
    assert type(r) is Outline
    drawn = r.render(k.realisation_for(r.accepts))
    assert np.array_equal(drawn, renderer_for("svg", size=(40, 30)).render(k.realisation_for(r.accepts)))
    assert "outline" in registry.copy().renderers
    registry.unregister("outline")
    with pytest.raises(CharliError, match="unknown renderer 'outline'"):
        renderer_for("outline", registry)


def test_a_plugins_renderer_comes_through_the_entry_points(plugin):
    r = renderer_for("sketch", size=(20, 20))
    assert type(r).__name__ == "Sketch" and type(r).__module__ == "charli_sketch"
    with pytest.raises(CharliError) as info:
        renderer_for("vulkan")
    assert "sketch" in info.value.format()     # the hint names the plug-in's renderer too
