"""Regenerate docs/gallery.md: one picture per example, rendered by Charli.

    .venv/bin/python docs/make_gallery.py

Each example under examples/ is rendered with the gl renderer in its default
look (`charli/render/look.py`: the key, fill and rim rig, soft shadows, the
ground that catches them) at the middle frame of its animation (frame 0 for a
static scene), seen through the default camera fitted over the whole
animation as `charli render` fits it, into docs/gallery/.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import charli  # noqa: E402
from charli.fileio import write_atomic  # noqa: E402
from charli.render import render  # noqa: E402
from charli.render.loop import animation_frames, hold_camera  # noqa: E402


SIZE = (480, 320)


def first_comment(path: Path) -> str:
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("//"):
            break
        lines.append(line[2:].strip())
    return " ".join(lines)


def main() -> None:
    out = ROOT / "docs" / "gallery"
    out.mkdir(parents=True, exist_ok=True)
    rows = ["# Gallery", "", "One picture per example, rendered by Charli's gl renderer in its default look at the "
            "middle of each animation, through the camera `charli render` would use for the whole animation. "
            "Regenerate with `.venv/bin/python docs/make_gallery.py`.", ""]
    for group in ("demo", "thesis", "modelling", "motion"):
        rows += [f"## examples/{group}", ""]
        for path in sorted((ROOT / "examples" / group).glob("*.charli")):
            k = charli.load(path)
            frames = animation_frames(k)
            frame = frames[len(frames) // 2]
            if group == "demo":   # the demo grows: seen when grown, as its poster is
                from charli.demo import POSTER_SECONDS

                frame = min(round(POSTER_SECONDS * k.fps), frames[-1])
            image = out / f"{group}_{path.stem}.png"
            camera = hold_camera(k, frames, SIZE, ground=True)
            render(k, str(image), frames=range(frame, frame + 1), size=SIZE, camera=camera)
            rows += [f"### {path.name}", "", first_comment(path), "",
                     f"![{path.stem}](gallery/{image.name})", ""]
            print(f"rendered {path.relative_to(ROOT)} (frame {frame}) -> {image.relative_to(ROOT)}")
    write_atomic(ROOT / "docs" / "gallery.md", "\n".join(rows))
    banner(out, ["demo_tree", "thesis_body_fixed", "thesis_h", "modelling_creature"])


def banner(out: Path, names: list[str]) -> None:
    """The README's picture: four of the gallery's, side by side."""
    import io

    from PIL import Image

    pictures = [Image.open(out / f"{n}.png").convert("RGB") for n in names]
    strip = Image.new("RGB", (sum(p.width for p in pictures), max(p.height for p in pictures)), "white")
    x = 0
    for p in pictures:
        strip.paste(p, (x, 0))
        x += p.width
    data = io.BytesIO()
    strip.save(data, format="PNG", optimize=True)
    write_atomic(out / "banner.png", data.getvalue())
    print(f"composed {out / 'banner.png'}")


if __name__ == "__main__":
    main()
