"""Helpers shared by test modules (test modules never import one another): snapshots of a
realisation to compare with a fresh traversal's, the W2 field of cubes, and plug-ins installed
into a folder as a distribution is."""

import numpy as np

import charli

SPIN = "rotatey({0 at 0 sec linear 360 at 2 sec})"


class World:
    """World matrices, equal when they agree to rounding: a patch multiplies a primitive's placement
    and its transforms in another order than a fresh traversal does (the records themselves, and
    their matrices, are compared exactly)."""

    def __init__(self, world) -> None:
        self.world = np.asarray(world)

    def __eq__(self, other) -> bool:
        if not isinstance(other, World):
            return NotImplemented
        a, b = self.world, other.world
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=1e-9, atol=1e-12))

    def __repr__(self) -> str:
        return f"World({self.world.shape})"


def snapshot(k: charli.Kernel):
    """A kernel's realisation as comparable values: records, world matrices, attributes, paths."""
    r = k.realisation
    records = [(x.kind, x.name, x.params, None if x.matrix is None else x.matrix.tobytes()) for x in r]
    attrs = [dict(a) for a in r.attributes()]
    return records, World(r.world), attrs, r.instance_paths()


def followed(shown: list, changes, now: list) -> list:
    """What a viewer that trusts a change report holds after applying it to `shown`: removed and
    added primitives, and only the aspects it names of the dirtied ones. `shown` and `now` (the new
    realisation) are per primitive (its record, its world matrix, its attributes), as the caller
    compares them."""
    if changes.added or changes.removed:
        removed, added = set(changes.removed), set(changes.added)
        kept = iter([v for j, v in enumerate(shown) if j not in removed])
        shown = [now[i] if i in added else next(kept) for i in range(len(now))]
    else:
        shown = list(shown)
    for i, aspects in changes.dirtied.items():
        g, m, a = shown[i]
        shown[i] = (now[i][0] if "geometry" in aspects else g, now[i][1] if "transform" in aspects else m,
                    now[i][2] if "attributes" in aspects or "geometry" in aspects else a)
    return shown


def grid_script(animated_every: int = 100, n: int = 100) -> str:
    """An n x n field of cubes of which every `animated_every`-th turns (bench/update.py's W2)."""
    lines = ["def field"]
    for i in range(n * n):
        x, z = i % n - n / 2, i // n - n / 2
        spin = f" {SPIN}" if i % animated_every == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({x}, 0, {z});")
    lines += ["end;", "field;"]
    return "\n".join(lines) + "\n"


SKETCH_PLUGIN = '''
from charli.render.svg import SVGRenderer


class Sketch(SVGRenderer):
    """An svg renderer under another name."""

    name = "sketch"


ENTRIES = [Sketch]
'''
"""A plug-in module whose entry point lists a renderer class (`install_plugin(..., "ENTRIES")`)."""


def install_plugin(folder, name: str, source: str, entry: str) -> None:
    """Install module `charli_<name>` (its `source`) into `folder` as a distribution does: beside it
    a `charli_<name>-1.0.dist-info` whose `charli.plugins` entry point `name` is `charli_<name>:<entry>`
    (a callable taking the registry, or a list of entries). Put `folder` on `sys.path` to have it found."""
    module = f"charli_{name}"
    (folder / f"{module}.py").write_text(source)
    info = folder / f"{module}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: charli-{name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[charli.plugins]\n{name} = {module}:{entry}\n")
