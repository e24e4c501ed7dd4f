"""The mitsuba renderer: the realisation mapped to Mitsuba 3's scene, path traced (the pbr extra)."""

import sys

import numpy as np
import pytest

import charli
from charli.errors import CharliError

FRONT = "camera(45) lookat(<0, 0, 5>, <0, 0, 0>);\n"


def test_without_the_extra_the_renderer_says_what_to_install(monkeypatch):
    from charli.render.mitsuba import mitsuba_module

    monkeypatch.setitem(sys.modules, "mitsuba", None)
    with pytest.raises(CharliError, match="Mitsuba 3") as err:
        mitsuba_module()
    assert "charli[pbr]" in err.value.hint


mi = pytest.importorskip("mitsuba", reason="the pbr extra is not installed (pip install 'charli[pbr]')")
from charli.render.mitsuba import MitsubaRenderer, roughness  # noqa: E402


def picture(text, size=(64, 48), spp=16, **options):
    k = charli.loads(text)
    with MitsubaRenderer(size=size, spp=spp, **options) as m:
        k.goto_frame(0)
        return m.render(k.realisation_for(m.accepts))


def test_a_lit_colour_reads_as_the_gl_renderer_reads_it():
    px = picture(FRONT + "dirlight(1) lookat(<0, 0, 1>, <0, 0, 0>); cube(1) colour(0.2, 0.5, 0.8);").astype(int)
    assert np.allclose(px[24, 32], [51, 128, 204], atol=2)
    amb = picture(FRONT + "ambient(0.5); cube(1) colour(1, 1, 1);", spp=64).astype(int)
    assert abs(amb[24, 32].mean() - 188) <= 4           # 0.5 linear as sRGB, as the gl renderer gives
    assert (picture(FRONT + "cube(1) translatex(9);")[0, 0] == 255).all()   # the background shows


def test_a_cube_over_a_floor_shadows_it():
    text = ("camera(40) lookat(<0, 6, 6>, <0, 0, 0>); dirlight(1) lookat(<-3, 5, 0>, <0, 0, 0>); ambient(0.2);"
            "cube(1) translate(0, 1, 0); cube(1) scale(6, 0.1, 6) translate(0, -0.05, 0) colour(0.7, 0.7, 0.7);")
    px = picture(text, size=(160, 120), spp=16).astype(int).sum(-1)
    floor = px[95:105, 10:30].mean()
    shadow = px[60:75, 95:115].min()
    assert shadow < floor - 150


def test_materials_follow_shininess_and_opacity():
    k = charli.loads(FRONT + "cube(1) shininess(30); sphere(1) opacity(0.5) translatex(3); cube(1) translatex(-3);")
    with MitsubaRenderer(size=(32, 24), spp=1) as m:
        d = m.scene_dict(k.goto_frame(0))
    bsdfs = sorted(v["bsdf"]["type"] for name, v in d.items() if name.startswith("mesh"))
    assert bsdfs == ["diffuse", "mask", "roughplastic"]
    assert roughness(30) == pytest.approx(0.25) and roughness(0) == 1.0
    assert d["sensor"]["fov"] == 45.0 and d["sensor"]["film"]["width"] == 32


def test_a_soft_object_is_cast_to_a_mesh_and_lines_are_drawn_as_tubes():
    text = FRONT + "blob(<0, 0, 0>, 1, 1); line(<-2, -1, 0>, <2, -1, 0>) linewidth(6);"
    k = charli.loads(text)
    with MitsubaRenderer(size=(64, 48), spp=4) as m:
        r = k.realisation_for(m.accepts)
        assert {p.name for p in r.prims} <= m.accepts
        px = m.render(r)
    assert (px.sum(-1) < 600).sum() > 50


def test_samples_per_pixel_are_taken_in_passes_that_add_up(monkeypatch):
    import mitsuba

    counts = []
    real = mitsuba.render
    monkeypatch.setattr(mitsuba, "render", lambda scene, spp, seed: counts.append((spp, seed)) or real(scene, spp=spp, seed=seed))
    picture(FRONT + "cube(1);", spp=37)
    assert sum(c for c, _ in counts) == 37 and len({s for _, s in counts}) == len(counts) == 16
    with pytest.raises(CharliError, match="at least 1"):
        MitsubaRenderer(spp=0)


def test_charli_render_with_the_mitsuba_renderer(tmp_path):
    from click.testing import CliRunner

    from charli.cli import main

    script = tmp_path / "s.charli"
    script.write_text("cube(1) colour(1, 0, 0);\n")
    out = tmp_path / "s.png"
    result = CliRunner().invoke(main, ["render", str(script), "-o", str(out), "--renderer", "mitsuba",
                                       "--spp", "4", "--size", "48x32"])
    assert result.exit_code == 0, result.output
    from PIL import Image

    px = np.asarray(Image.open(out)).astype(int)
    assert px.shape == (32, 48, 3) and (px[..., 0] > px[..., 1] + 60).sum() > 40
