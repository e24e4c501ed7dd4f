"""The studio on big scripts, in headless Chromium, as a user works (issue 16, point 4).

Workloads (10,000 cubes each, the same 100 turning):
  small   the pair of objects of the tests (two statements): the baseline of the same run
  W2      10,000 statements in one definition; every hundredth turns (bench/update.py's field)
  W2-flat the same field as one `for` loop with an `if` (issue 14's loop field)

For each, measured by the page itself (window.charliStudio.state, frontend/src/main.js):
  keystroke  at frame 24, a digit of the spin's `360` typed over (the turning cubes turn to another
             angle), one keystroke at a time: from the keystroke (the transaction's time) to the
             drawing of the first frame of a text that holds it (median)
  slider     that number dragged on its slider at frame 24: scene updates answered per second
  play       the animation played with "every frame": frames drawn per second, and bytes per frame
  highlight  the largest highlight message for the cursor on the turning statement and on `def field`
Goals: keystroke <= 100 ms, slider >= 20 updates/s, W2-flat plays at >= 13 frames/s, highlight <= 2 KB.

Figures are taken with whatever else runs on the machine: the ratios against `small`, measured in the
same run, are the ones to compare between runs.

    flock /tmp/charli-bench.lock python bench/studio.py [--keys 15] [--seconds 5] [--only W2-flat]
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
from update import grid_script  # bench/: this script's own folder, first on sys.path

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]
SPIN = "rotatey({0 at 0 sec linear 360 at 4 sec})"
SMALL = f"""def pair
    cube(1) colour(0.9, 0.1, 0.1) {SPIN} translatex(-1.5);
    sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5);
end;
pair;
"""
FLAT = f"""def field
    for i = 0 to 9999
        if (i % 100 = 0)
            cube(0.8) {SPIN} translate(i % 100 - 50, 0, floor(i / 100) - 50);
        else
            cube(0.8) translate(i % 100 - 50, 0, floor(i / 100) - 50);
        end;
    end;
end;
field;
"""


def w2() -> str:
    return grid_script(100).replace("rotatey({0 at 0 sec linear 360 at 100/24 sec})", SPIN)


class Session:
    """`charli studio` on a script, and a page on it."""

    def __init__(self, browser, name: str, text: str, size) -> None:
        self.tmp = tempfile.TemporaryDirectory()
        path = os.path.join(self.tmp.name, f"{name}.charli")
        with open(path, "w") as f:
            f.write(text)
        self.proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", path], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        url = self.proc.stdout.readline().strip()
        self.page = browser.new_page(viewport={"width": size[0], "height": size[1]})
        self.received: list[tuple[str, int]] = []
        self.page.on("websocket", lambda ws: ws.on("framereceived", self._frame))
        t0 = time.perf_counter()
        self.page.goto(url)
        self.page.wait_for_function("() => window.charliStudio && window.charliStudio.viewport.stats.frameRenders > 0",
                                    timeout=600_000)
        self.opened = time.perf_counter() - t0
        self.text = text

    def _frame(self, payload) -> None:
        if isinstance(payload, str):
            import json

            self.received.append((json.loads(payload)["type"], len(payload.encode())))

    def js(self, expression):
        return self.page.evaluate(expression)

    def settled(self, timeout=600_000) -> None:
        self.page.wait_for_function("() => { const s = window.charliStudio; return s.editor.inStep && "
                                    "s.state.viewVersion === s.editor.version && s.viewport.version === s.editor.version; }",
                                    timeout=timeout)

    def cursor(self, offset: int) -> None:
        self.js(f"() => {{ const e = window.charliStudio.editor; e.select({offset}, {offset}); e.view.focus(); }}")

    def close(self) -> None:
        self.page.close()
        self.proc.terminate()
        self.proc.wait(timeout=30)
        self.tmp.cleanup()


def keystrokes(s: Session, keys: int) -> float:
    """Median milliseconds from a keystroke on a digit of the spin's 360 to its frame drawn."""
    at = s.text.index("360") + 1                     # the 6
    s.js("() => { window.charliStudio.state.latency.length = 0; }")
    for k in range(keys):
        s.js(f"() => {{ const e = window.charliStudio.editor; e.select({at}, {at + 1}); e.view.focus(); }}")
        s.page.keyboard.type("5" if k % 2 == 0 else "6")
        s.settled()
    latency = s.js("() => window.charliStudio.state.latency.slice()")
    return statistics.median(latency)


def slider(s: Session, seconds: float) -> float:
    """Drag updates answered per second while the spin's 360 is dragged on its slider.

    The slider moves as a mouse held on it does, 60 times a second (an input event each animation
    frame, sent in the page: driven from here, Playwright's round trip per move would be what is
    measured), and the page sends what it can: one drag in flight, the latest value next."""
    s.cursor(s.text.index("360") + 1)
    s.page.wait_for_function("() => !document.getElementById('slider').hidden")
    s.js("() => { window.charliStudio.state.dragAnswers.length = 0; }")
    s.page.evaluate("""(ms) => new Promise((done) => {
        const range = document.getElementById('slider-range'), lo = Number(range.min), hi = Number(range.max);
        let t0 = null;
        const step = (now) => {
            t0 ??= now;
            const k = Math.round((now - t0) / (1000 / 60));
            range.value = String(lo + (hi - lo) * (0.5 + 0.3 * ((k % 40) / 40)));
            range.dispatchEvent(new Event('input', { bubbles: true }));
            if (now - t0 < ms) requestAnimationFrame(step);
            else { range.dispatchEvent(new Event('change', { bubbles: true })); done(); }
        };
        requestAnimationFrame(step);
    })""", seconds * 1000)
    s.settled()
    times = s.js("() => window.charliStudio.state.dragAnswers.slice()")
    if len(times) < 2:
        return 0.0
    return (len(times) - 1) / ((times[-1] - times[0]) / 1000)


def play(s: Session, seconds: float) -> tuple[float, float]:
    """Frames drawn per second playing every frame, and the median bytes a frame."""
    s.js("() => { document.getElementById('every-frame').checked = true;"
         " window.charliStudio.viewport.stats.log.length = 0; window.charliStudio.viewport.stats.renderTimes.length = 0; }")
    s.page.click("#play")
    time.sleep(seconds)
    s.page.click("#play")
    time.sleep(0.5)
    stats = s.js("() => { const v = window.charliStudio.viewport.stats; return {t: v.renderTimes.slice(), log: v.log.slice()}; }")
    t = stats["t"]
    rate = (len(t) - 1) / ((t[-1] - t[0]) / 1000) if len(t) > 1 else 0.0
    return rate, statistics.median(e["bytes"] for e in stats["log"]) if stats["log"] else 0.0


def highlight(s: Session) -> int:
    """The largest highlight message, the cursor on the turning statement and on the first definition."""
    s.received.clear()
    for where in ("cube(0.8) rotatey", "def "):
        if where in s.text:
            s.cursor(s.text.index(where) + 1)
            s.page.wait_for_timeout(300)
            s.settled()
            s.page.wait_for_timeout(300)
    return max((n for t, n in s.received if t == "highlight"), default=0)


def goto(s: Session, frame: int) -> None:
    s.page.fill("#frame", str(frame))
    s.page.press("#frame", "Enter")
    s.page.wait_for_function(f"() => window.charliStudio.viewport.frame === {frame}", timeout=600_000)


def run(browser, name: str, text: str, args, size) -> dict:
    s = Session(browser, name, text, size)
    try:
        out = {"name": name, "opened": s.opened}
        out["highlight"] = highlight(s)
        goto(s, 24)
        out["keystroke"] = keystrokes(s, args.keys)
        out["slider"] = slider(s, args.seconds)
        out["fps"], out["bytes"] = play(s, args.seconds)
        return out
    finally:
        s.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keys", type=int, default=15)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--only", default=None, help="one workload (small, W2, W2-flat)")
    args = ap.parse_args()
    if not os.path.exists(CHROMIUM):
        raise SystemExit(f"no Chromium at {CHROMIUM}: apt-get install chromium")
    from playwright.sync_api import sync_playwright

    from charli.kernel.kernel import Kernel

    size = tuple(int(x) for x in args.size.lower().split("x"))
    workloads = [("small", SMALL), ("W2", w2()), ("W2-flat", FLAT)]
    if args.only:
        workloads = [w for w in workloads if w[0] in ("small", args.only)]
    print(f"kernel: update_source {'present' if hasattr(Kernel, 'update_source') else 'absent (a full parse per edit)'}"
          f"; viewport {size[0]}x{size[1]}; {args.keys} keystrokes, {args.seconds:g} s of slider and of play each")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        try:
            base = None
            for name, text in workloads:
                r = run(browser, name, text, args, size)
                base = base or r
                print(f"{name:8s} opened {r['opened']:6.2f} s | keystroke median {r['keystroke']:7.1f} ms "
                      f"({r['keystroke'] / base['keystroke']:5.1f}x small; goal <= 100) | slider "
                      f"{r['slider']:5.1f} updates/s (goal >= 20) | play {r['fps']:5.1f} frames/s, "
                      f"{r['bytes']:,.0f} B a frame | highlight {r['highlight']:,} B (goal <= 2048)", flush=True)
        finally:
            browser.close()


if __name__ == "__main__":
    main()
