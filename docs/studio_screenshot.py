"""Take docs/studio.png: Charli Studio posing the thesis's tree, in headless Chromium (Playwright).

    .venv/bin/python docs/studio_screenshot.py [--example examples/thesis/tree.charli] [-o docs/studio.png]

The example is copied to a temporary folder (so nothing of the project is
written but the picture), with a sway put on its first branch (`--sway`), and
`charli studio` serves it. The page is shown after a click on the trunk (its
statement selected, its instances outlined, the move gizmo on it) with the
cursor then put on the sway's interpolation: its cues are on the timeline.
Needs Debian's Chromium at /usr/bin/chromium.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from charli.fileio import write_atomic  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--example", default=str(ROOT / "examples" / "thesis" / "tree.charli"))
    ap.add_argument("--sway", default="rotatez( 30 )", help="the transform given an interpolation")
    ap.add_argument("--pick", default="0,1.2,0", help="the point clicked in the viewport (world x,y,z)")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "studio.png"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / Path(args.example).name
        shutil.copy(args.example, script)
        text = script.read_text()
        if args.sway in text:
            name = args.sway.split("(")[0]
            text = text.replace(args.sway, f"{name}( {{ 20 at 0 sec ease 40 at 1 sec ease 20 at 2 sec }} )", 1)
            script.write_text(text)
        proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", str(script)], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            url = proc.stdout.readline().strip()
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
                page = browser.new_page(viewport={"width": 1400, "height": 780}, device_scale_factor=1)
                page.goto(url)
                page.wait_for_function("() => window.charliStudio && window.charliStudio.viewport.stats.frameRenders > 0",
                                       timeout=120_000)
                point = [float(v) for v in args.pick.split(",")]
                p = page.evaluate(f"() => window.charliStudio.viewport.toPixel({point})")
                box = page.locator("#viewport canvas").bounding_box()
                page.mouse.click(box["x"] + p["x"], box["y"] + p["y"])
                page.wait_for_function("() => window.charliStudio.posing.target !== null", timeout=60_000)
                if "{ 20 at" in text:
                    at = text.index("40 at 1 sec") + 1
                    page.evaluate(f"() => {{ const e = window.charliStudio.editor; e.select({at}, {at}); }}")
                    page.wait_for_function("() => document.querySelectorAll('#cues .cue').length === 3")
                page.wait_for_function("() => window.charliStudio.viewport.highlighted.size > 0")
                page.mouse.move(box["x"] + 10, box["y"] + 10)
                page.wait_for_timeout(800)
                png = page.screenshot()
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    write_atomic(args.output, png)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
