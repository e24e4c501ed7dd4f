"""The tour notebook in JupyterLab, in Debian's Chromium (Playwright): run every cell, see the viewers drawn.

JupyterLab listens on loopback with a token; the page runs the notebook from its Run menu, as a user
would, and the test reads what the widget's front end drew: the viewport's canvas must show the scene
(pixels other than the background), and the widget reports the frames it drew. Skipped (with the
reason) where Chromium, Playwright or JupyterLab is missing; .ci/run and the dev extras install them.
"""

import io
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]
ROOT = Path(__file__).resolve().parents[2]
BACKGROUND = (0xF2, 0xF4, 0xF7)

if not os.path.exists(CHROMIUM):
    pytest.skip(f"no Chromium at {CHROMIUM} (Debian's package `chromium`; .ci/run installs it)",
                allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package (the dev extras) is needed")
pytest.importorskip("jupyterlab", reason="JupyterLab (the dev extras) is needed")
Image = pytest.importorskip("PIL.Image")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def lab(tmp_path):
    """JupyterLab on loopback, serving a copy of the examples the tour needs."""
    for sub in ("thesis", "notebooks"):
        (tmp_path / "examples" / sub).mkdir(parents=True)
    shutil.copy(ROOT / "examples" / "thesis" / "tree.charli", tmp_path / "examples" / "thesis")
    shutil.copy(ROOT / "examples" / "notebooks" / "tour.ipynb", tmp_path / "examples" / "notebooks")
    port, token = _free_port(), secrets.token_hex(16)
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(tmp_path / "config"), "JUPYTER_RUNTIME_DIR": str(tmp_path / "run"),
           "JUPYTERLAB_SETTINGS_DIR": str(tmp_path / "settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "workspaces")}
    proc = subprocess.Popen([sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
                             f"--ServerApp.port={port}", f"--IdentityProvider.token={token}",
                             f"--ServerApp.root_dir={tmp_path}", "--ServerApp.port_retries=0",
                             "--LabApp.news_url=", "--LabServerApp.extension_manager=readonly", "--allow-root"],
                            env=env, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "lab.log", "w"))
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
            break
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                pytest.fail("JupyterLab did not start:\n" + (tmp_path / "lab.log").read_text()[-3000:])
            time.sleep(0.3)
    yield f"{base}/lab/tree/examples/notebooks/tour.ipynb?token={token}", tmp_path
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()


def test_jupyterlab_runs_the_tour_and_draws_the_viewers(lab):
    url, folder = lab
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=60_000)
        # the kernel started and idle (the status bar says so), then Run > Run All Cells
        page.wait_for_function("() => /\\| Idle/.test(document.querySelector('#jp-main-statusbar')"
                               "?.innerText || '')", timeout=120_000)
        page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
        page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
        page.wait_for_function("() => document.querySelectorAll('.charli-widget').length >= 3 && "
                               "[...document.querySelectorAll('.charli-widget')].some("
                               "w => Number(w.dataset.drawn || 0) > 0 && Number(w.dataset.instances || 0) > 0)",
                               timeout=180_000)
        widget = page.locator(".charli-widget").first
        widget.scroll_into_view_if_needed()
        page.wait_for_function("() => Number(document.querySelector('.charli-widget').dataset.drawn || 0) > 0",
                               timeout=60_000)
        picture = np.asarray(Image.open(io.BytesIO(widget.locator("canvas").screenshot())).convert("RGB"), dtype=int)
        browser.close()
    away = np.abs(picture - np.array(BACKGROUND)).max(axis=2) > 24
    assert away.mean() > 0.005, f"the canvas shows only the background ({away.sum()} of {away.size} pixels)"
    assert not [e for e in errors if "charli" in e.lower() or "widget" in e.lower()], errors
