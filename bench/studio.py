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
The keystroke is also split into the page's part (the keystroke to its edit sent, and the scene's packet
to its frame drawn) and the wait between (the server's work and the wire).
--compare runs each workload a second time drawn as the viewport drew before the tiles (the moving
layer's ground whole, every frame drawn whole: `viewport.confined` and `viewport.tiled` off), in the
same run, and prints the ratios.
Goals: keystroke <= 100 ms, slider >= 20 updates/s, W2-flat plays at >= 13 frames/s, highlight <= 2 KB.

Figures are taken with whatever else runs on the machine: the ratios against `small`, measured in the
same run, are the ones to compare between runs.

    flock /tmp/charli-bench.lock python bench/studio.py [--keys 15] [--seconds 5] [--only W2-flat] [--compare]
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

    def __init__(self, browser, name: str, text: str, size, whole: bool = False) -> None:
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
        if whole:   # drawn as before the tiles (see --compare)
            self.js("() => { const v = window.charliStudio.viewport; v.confined = false; v.tiled = false; v.requestRender(); }")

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


# the times (performance.now) of each keystroke, edit sent, scene packet arrived and frame drawn
TIMES = """() => { const s = window.charliStudio, ch = s.channel, v = s.viewport, log = window.benchTimes = [];
  const at = (what) => log.push([what, performance.now()]);
  const send = ch.send.bind(ch); ch.send = (m) => { if (m.type === 'push') at('push'); return send(m); };
  const apply = v.apply.bind(v); v.apply = (p, b) => { at('packet'); apply(p, b); };
  const drawn = v.onFrameDrawn; v.onFrameDrawn = (f) => { at('shown'); drawn(f); };
  s.editor.view.dom.addEventListener('keydown', () => at('key'), true);
}"""


def keystrokes(s: Session, keys: int) -> tuple[float, float, float]:
    """Median milliseconds from a keystroke on a digit of the spin's 360 to its frame drawn; of it, the
    page's part (keystroke to edit sent, packet to frame drawn) and the wait for the packet between."""
    at = s.text.index("360") + 1                     # the 6
    s.js("() => { window.charliStudio.state.latency.length = 0; }")
    s.js(TIMES)
    for k in range(keys):
        s.js(f"() => {{ const e = window.charliStudio.editor; e.select({at}, {at + 1}); e.view.focus(); }}")
        s.page.keyboard.type("5" if k % 2 == 0 else "6")
        s.settled()
    latency = s.js("() => window.charliStudio.state.latency.slice()")
    page, wait = [], []
    for run in split_runs(s.js("() => window.benchTimes")):
        key, push = run.get("key"), run.get("push")
        packet = next((t for w, t in run["events"] if w == "packet" and push is not None and t > push), None)
        shown = next((t for w, t in run["events"] if w == "shown" and packet is not None and t >= packet), None)
        if None not in (key, push, packet, shown):
            page.append((push - key) + (shown - packet))
            wait.append(packet - push)
    return statistics.median(latency), statistics.median(page), statistics.median(wait)


def split_runs(log):
    """The events after each keystroke, up to the next: the first time of each kind, and all in order."""
    runs = []
    for what, t in log:
        if what == "key":
            runs.append({"key": t, "events": []})
        elif runs:
            runs[-1].setdefault(what, t)
            runs[-1]["events"].append((what, t))
    return runs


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


def run(browser, name: str, text: str, args, size, whole: bool = False) -> dict:
    s = Session(browser, name, text, size, whole)
    try:
        out = {"name": name, "opened": s.opened}
        out["highlight"] = highlight(s)
        goto(s, 24)
        out["keystroke"], out["page"], out["wait"] = keystrokes(s, args.keys)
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
    ap.add_argument("--compare", action="store_true", help="each workload drawn as before the tiles too")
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
                      f"({r['keystroke'] / base['keystroke']:5.1f}x small; goal <= 100; the page {r['page']:.0f} ms, "
                      f"waiting {r['wait']:.0f} ms) | slider "
                      f"{r['slider']:5.1f} updates/s (goal >= 20) | play {r['fps']:5.1f} frames/s, "
                      f"{r['bytes']:,.0f} B a frame | highlight {r['highlight']:,} B (goal <= 2048)", flush=True)
                if args.compare:
                    w = run(browser, name, text, args, size, whole=True)
                    print(f"{'':8s} drawn whole: keystroke {w['keystroke']:7.1f} ms (the page {w['page']:.0f} ms) | "
                          f"slider {w['slider']:5.1f} updates/s | play {w['fps']:5.1f} frames/s | by tiles: keystroke "
                          f"{r['keystroke'] / w['keystroke']:4.2f}x, slider {r['slider'] / max(w['slider'], 1e-9):4.2f}x, "
                          f"play {r['fps'] / max(w['fps'], 1e-9):4.2f}x", flush=True)
        finally:
            browser.close()


if __name__ == "__main__":
    main()
