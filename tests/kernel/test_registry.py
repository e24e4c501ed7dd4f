"""Registries: a new type is one class and one registration, usable at once and animatable."""

from importlib import metadata

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.kernel.registry import Registry
from charli.types.base import Param, Transform
from helpers import install_plugin


class Shear(Transform):
    """Shear x by y: shear(k) maps (x, y, z) to (x + k*y, y, z)."""

    name = "shear"
    params = (Param("k"),)

    def matrix(self, args):
        m = np.eye(4)
        m[0, 1] = args[0]
        return m


def test_a_registered_type_is_usable_from_scripts_and_animatable():
    reg = Registry.default()
    reg.register(Shear)
    k = charli.loads("cube(1) shear({ 0 at 0 sec linear 2 at 2 sec });", registry=reg)
    k.goto_time(1)
    world = next(k.realisation.primitives())[1]
    assert world[0, 1] == pytest.approx(1.0)
    with pytest.raises(CharliError):
        charli.loads("cube(1) shear(1);")  # not in the default registry


def test_plugins_register_through_the_entry_point_group(monkeypatch):
    class FakeEntryPoint:
        name, value = "shear-plugin", "tests:register"

        def load(self):
            return lambda registry: registry.register(Shear)

    real = metadata.entry_points
    monkeypatch.setattr(metadata, "entry_points",
                        lambda group=None, **kw: [FakeEntryPoint()] if group == "charli.plugins" else real(group=group, **kw))
    reg = Registry.default()
    assert reg.transforms["shear"].name == "shear"
    charli.loads("cube(1) shear(0.5);", registry=reg).goto_frame(0)


def test_a_broken_plugin_is_a_charli_error(monkeypatch):
    class Broken:
        name, value = "broken", "nowhere:thing"

        def load(self):
            raise ImportError("no module named nowhere")

    monkeypatch.setattr(metadata, "entry_points", lambda group=None, **kw: [Broken()])
    with pytest.raises(CharliError, match="plug-in `broken`"):
        Registry.default()


SHEAR_PLUGIN = """
from charli.types.base import Param, Transform
import numpy as np


class Shear(Transform):
    \"\"\"A shear of x by y.\"\"\"
    name = "shear"
    params = (Param("k", "number"),)

    def matrix(self, args):
        m = np.eye(4)
        m[0, 1] = args[0]
        return m


def register(registry):
    registry.register(Shear)
"""


def fresh_process(code: str, path) -> list[str]:
    import subprocess
    import sys

    env = {**__import__("os").environ, "PYTHONPATH": str(path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return done.stdout.split()


def test_a_cold_load_finds_plugins_without_importing_importlib_metadata_when_there_are_none(tmp_path):
    probe = ("import sys, charli; charli.loads('cube(1);').goto_frame(0); "
             "print('importlib.metadata' in sys.modules)")
    assert fresh_process(probe, tmp_path) == ["False"]       # (50 ms of every command's start)
    install_plugin(tmp_path, "shear", SHEAR_PLUGIN, "register")   # an installed plug-in: found, and loaded
    probe = ("import charli; k = charli.loads('cube(1) shear(0.5);'); "
             "print(' '.join(r.name for r in k.goto_frame(0).records if r.name))")
    assert "shear" in fresh_process(probe, tmp_path)


def test_a_name_cannot_be_two_kinds_of_type():
    class Clash(Transform):
        """A transform named like a primitive."""
        name = "cube"
        params = ()

        def matrix(self, args):
            return np.eye(4)

    with pytest.raises(CharliError, match="already a primitive"):
        Registry.default().register(Clash)


def test_changing_a_registry_entry_invalidates_the_realisation():
    reg = Registry.default()
    reg.register(Shear)
    k = charli.loads("cube(1) shear(1);", registry=reg)
    k.goto_frame(0)

    class Shear2(Shear):
        """Shear twice as much."""

        def matrix(self, args):
            return super().matrix((2 * args[0],))

    reg.register(Shear2)
    k.goto_frame(0)
    assert next(k.realisation.primitives())[1][0, 1] == pytest.approx(2.0)


def test_unregistering_a_used_type_is_reported_at_the_next_update():
    reg = Registry.default()
    reg.register(Shear)
    k = charli.loads("cube(1) shear(1);", registry=reg)
    k.goto_frame(0)
    reg.unregister("shear")
    with pytest.raises(CharliError, match="unknown transform, attribute or operation `shear`"):
        k.goto_frame(0)


def test_each_default_registry_is_its_own():
    """The shipped entries are registered once a process and each default registry is a copy of
    them: what one kernel's registry gains or loses, another's does not."""
    a = Registry.default()
    a.unregister("cube")
    a.register(Shear)
    b = Registry.default()
    assert "cube" in b.primitives and "shear" not in b.transforms
    assert "cube" not in a.primitives and "shear" in a.transforms
    with pytest.raises(CharliError, match="cube"):
        charli.loads("cube(1);", registry=a).goto_frame(0)
    assert len(charli.loads("cube(1) translatex(1);", registry=b).goto_frame(0).prims) == 1
    assert len(Registry.default().conversions) == len(b.conversions)


def test_a_plugin_installed_while_the_process_runs_is_found_at_the_next_load(tmp_path):
    """The scan for plug-in declarations is kept per folder, so each load does not open every
    entry_points.txt on the path; installing a distribution changes its folder, and the next load
    finds it (as a reinstalled or removed one is dropped)."""
    (tmp_path / "charli_shear.py").write_text(SHEAR_PLUGIN)
    probe = f"""
import pathlib, charli
from charli.errors import CharliError
folder = pathlib.Path({str(tmp_path)!r})
def loads_shear():
    try:
        charli.loads('cube(1) shear(0.5);')
        return "found"
    except CharliError:
        return "unknown"
print(loads_shear())
info = folder / "charli_shear-1.0.dist-info"
info.mkdir()
(info / "METADATA").write_text("Metadata-Version: 2.1\\nName: charli-shear\\nVersion: 1.0\\n")
(info / "entry_points.txt").write_text("[charli.plugins]\\nshear = charli_shear:register\\n")
print(loads_shear())
"""
    assert fresh_process(probe, tmp_path) == ["unknown", "found"]


def test_a_second_load_reads_no_entry_points_file(tmp_path):
    """Each `charli.loads` asks which plug-ins are installed; after the first, the answer for the
    folders on the path that have not changed is kept (it opened every entry_points.txt on the
    path, about 160 files here, at every load)."""
    probe = """
import sys, charli
charli.loads('cube(1);')
opened = []
sys.addaudithook(lambda event, args: opened.append(str(args[0])) if event == "open" else None)
charli.loads('cube(1);')
print(sum(name.endswith("entry_points.txt") for name in opened))
"""
    assert fresh_process(probe, tmp_path) == ["0"]
