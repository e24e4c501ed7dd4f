"""Take docs/studio.png: Charli Studio editing the thesis's tree, in headless Chromium (Playwright).

    .venv/bin/python docs/studio_screenshot.py [--example examples/thesis/tree.charli] [-o docs/studio.png]

The example is copied to a temporary folder (so nothing of the project is
written but the picture), `charli studio` serves it, and the page is shown
with the cursor on a number of the fourth `tree` statement: the slider is
up on that number and the instances the statement makes are highlighted.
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
    ap.add_argument("--on", default="rotatez( 60 )", help="the text whose number gets the cursor")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "studio.png"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / Path(args.example).name
        shutil.copy(args.example, script)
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
                text = script.read_text()
                at = text.index(args.on) + args.on.index("(") + 3
                page.evaluate(f"() => {{ const e = window.charliStudio.editor; e.select({at}, {at}); e.view.focus(); }}")
                page.wait_for_function("() => !document.getElementById('slider').hidden")
                page.wait_for_function("() => window.charliStudio.viewport.highlighted.size > 0")
                page.wait_for_timeout(500)
                png = page.screenshot()
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    write_atomic(args.output, png)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
