"""The studio playing the W2 field in headless Chromium (issue 8).

W2      10,000 cubes on a 100 x 100 grid in one definition; every hundredth
        (1%) turns (bench/update.py's field).
W2-all  the same grid with every cube turning (the honesty case: everything
        changes, so everything travels).

`charli studio` serves the script; Debian's Chromium (headless, software
WebGL) opens the page and plays it with "every frame" on, so each next frame
is asked for as soon as the previous one is drawn: the rate measured is the
whole loop's — the server's update and packet, the WebSocket, the page
applying the packet to its instance buffers and drawing 10,000 cubes. (In
real time the page asks for the frame of the moment, at most the scene's 24
frames/s; that is measured too.) Bytes are the binary scene packets as sent
(before the WebSocket's compression). Goals: >= 30 frames/s in the viewport,
<= 2 KB per changed instance.

    python bench/studio.py [--seconds 8] [--size 1280x720] [--all]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from update import grid_script  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]


def play(page, seconds: float, every_frame: bool) -> dict:
    """Play for `seconds`; frames drawn per second and what the packets carried."""
    page.evaluate(f"() => {{ document.getElementById('every-frame').checked = {str(every_frame).lower()};"
                  " window.charliStudio.viewport.stats.log.length = 0;"
                  " window.charliStudio.viewport.stats.renderTimes.length = 0; }")
    page.click("#play")
    time.sleep(seconds)
    page.click("#play")   # pause
    time.sleep(0.3)
    stats = page.evaluate("() => { const s = window.charliStudio.viewport.stats;"
                          " return {times: s.renderTimes.slice(), log: s.log.slice()}; }")
    times, log = stats["times"], [e for e in stats["log"] if e["frame"] is not None]
    if len(times) < 2:
        raise SystemExit("no frames were drawn while playing")
    rate = (len(times) - 1) / ((times[-1] - times[0]) / 1000)
    changed = [e["added"] + e["removed"] + e["moved"] + e["looks"] + e["reshaped"] for e in log]
    per = [e["bytes"] / c for e, c in zip(log, changed) if c]
    return {"fps": rate, "frames": len(times), "bytes": statistics.median(e["bytes"] for e in log),
            "changed": statistics.median(changed), "per_changed": statistics.median(per) if per else 0.0}


def run(browser, name: str, text: str, seconds: float, size: tuple[int, int]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"{name}.charli")
        with open(path, "w") as f:
            f.write(text)
        proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", path], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            url = proc.stdout.readline().strip()
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            t0 = time.perf_counter()
            page.goto(url)
            page.wait_for_function("() => window.charliStudio && window.charliStudio.viewport.stats.frameRenders > 0",
                                   timeout=120_000)
            opened = time.perf_counter() - t0
            first = page.evaluate("() => window.charliStudio.viewport.stats.log[0].bytes")
            canvas = page.locator("#viewport canvas").bounding_box()
            fast = play(page, seconds, every_frame=True)
            real = play(page, min(seconds, 4.0), every_frame=False)
            page.close()
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    print(f"{name:7s} opened in {opened:5.2f} s (first packet {first / 1e6:.2f} MB) | viewport "
          f"{canvas['width']:.0f}x{canvas['height']:.0f} | every frame: {fast['fps']:5.1f} frames/s "
          f"({fast['frames']} drawn) | real time: {real['fps']:4.1f} frames/s | packet median "
          f"{fast['bytes']:,.0f} B for {fast['changed']:.0f} changed instances = "
          f"{fast['per_changed']:.0f} B per changed instance")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--all", action="store_true", help="also W2-all (every cube turning)")
    args = ap.parse_args()
    if not os.path.exists(CHROMIUM):
        raise SystemExit(f"no Chromium at {CHROMIUM}: apt-get install chromium")
    from playwright.sync_api import sync_playwright

    size = tuple(int(x) for x in args.size.lower().split("x"))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            run(browser, "W2", grid_script(100), args.seconds, size)
            if args.all:
                run(browser, "W2-all", grid_script(1), args.seconds, size)
        finally:
            browser.close()


if __name__ == "__main__":
    main()
