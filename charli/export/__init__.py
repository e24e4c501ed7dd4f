"""Exporters: a kernel's animated scene as files for other tools.

    from charli.export import export
    export(kernel, "out/scene.glb")                  # the whole animation
    export(kernel, "out/scene.obj", frames=range(0, 10))

The file's suffix picks the exporter (`EXPORTERS`): `.glb`/`.gltf` (glTF 2.0
with animation), `.usda`/`.usdc`/`.usd` (USD with time samples), `.obj` (with
MTL, a file per frame), `.rib` (RenderMan, every frame in one file) and
`.pov` (POV-Ray, a scene per frame). `frames` defaults to the animation
(`charli.export.sampling.animation_frames`: frame 0 to the last cue, frame 0
alone for a static scene); `fps` sets the kernel's frame rate first. Each
exporter writes every file atomically and returns the paths it wrote; the
per-frame formats name a single frame's file as given (`scene.obj`) and
several frames' files by frame number (`scene_0000.obj`, `scene_0001.obj`,
...). Importing this package loads neither pygltflib nor usd-core.
"""

from __future__ import annotations

import importlib
import os

from ..errors import CharliError, CharliFileError

# suffix -> (module, description)
EXPORTERS: dict[str, tuple[str, str]] = {
    ".glb": ("gltf", "glTF 2.0 binary"),
    ".gltf": ("gltf", "glTF 2.0 JSON, buffer embedded"),
    ".usda": ("usd", "USD text"),
    ".usdc": ("usd", "USD binary (crate)"),
    ".usd": ("usd", "USD (crate)"),
    ".obj": ("obj", "Wavefront OBJ with MTL, a file per frame"),
    ".rib": ("rib", "RenderMan RIB, every frame"),
    ".pov": ("pov", "POV-Ray scene, a file per frame"),
}


def exporter_for(path) -> "object":
    """The exporter module for a file name, by its suffix."""
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    entry = EXPORTERS.get(suffix)
    if entry is None:
        known = ", ".join(EXPORTERS)
        raise CharliError(f"cannot export to a file with the suffix {suffix or '(none)'!r}",
                          hint=f"write one of {known}", file=os.fspath(path))
    return importlib.import_module(f".{entry[0]}", __name__)


def export(kernel, path, frames: range | None = None, fps: float | None = None, **options) -> list[str]:
    """Write the kernel's scene over `frames` to `path`; returns the files written."""
    module = exporter_for(path)
    if fps is not None:
        kernel.fps = fps
    if frames is None:
        from .sampling import animation_frames

        frames = animation_frames(kernel)
    if not isinstance(frames, range):
        frames = list(frames)
    if not len(frames):
        raise CharliError("no frames to export")
    directory = os.path.dirname(os.path.abspath(os.fspath(path)))
    if not os.path.isdir(directory):
        raise CharliFileError(f"cannot write it: the folder {directory} does not exist", file=os.fspath(path))
    return module.write(kernel, os.fspath(path), frames, **options)


__all__ = ["EXPORTERS", "export", "exporter_for"]
