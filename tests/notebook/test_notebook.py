"""Charli in Jupyter: the viewer's feed, the display of kernels, `%%charli`, and the tour notebook executed
with nbclient and ipykernel."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

import charli
from charli.notebook.viewer import Viewer
from charli.studio.protocol import decode_packet

ROOT = Path(__file__).resolve().parents[2]
WIDGET = "application/vnd.jupyter.widget-view+json"


class Sent:
    """The custom messages a viewer sends its views (as the comm would carry them)."""

    def __init__(self, viewer):
        self.messages = []
        viewer.send = lambda content, buffers=None: self.messages.append((content, buffers))

    def packets(self):
        return [decode_packet(bytes(b[0])) for c, b in self.messages if c["type"] == "packet"]


def test_import_charli_imports_nothing_of_the_notebook():
    code = ("import sys, charli; k = charli.loads('cube;'); "
            "print(sorted(m for m in ('anywidget', 'traitlets', 'IPython', 'charli.notebook') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_under_ipython_kernels_display_as_viewers_and_the_magic_exists():
    code = """
import sys
from IPython.core.interactiveshell import InteractiveShell
shell = InteractiveShell.instance()
import charli
assert "charli" in shell.magics_manager.magics["cell"]
assert "anywidget" not in sys.modules, "registering imports nothing heavy"
data, _ = shell.display_formatter.format(charli.loads("cube(1);"))
assert "application/vnd.jupyter.widget-view+json" in data, data.keys()
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


def test_a_view_gets_the_scene_then_what_changes():
    k = charli.load(ROOT / "examples" / "thesis" / "h_animated.charli")
    v = Viewer(k)
    sent = Sent(v)
    v._message(v, {"type": "ready", "aspect": 1.5}, [])
    (header, sections), = sent.packets()
    assert header["type"] == "scene" and v.instances == len(list(k.realisation.primitives())) > 0
    assert sent.messages[-1][0]["type"] == "framing"
    v._message(v, {"type": "frame", "frame": 12}, [])
    header, _ = sent.packets()[-1]
    assert header["type"] == "delta" and header["frame"] == 12 and v.frame == 12 and v.last_packet == "delta"
    assert sent.messages[-1][0]["answer"] is True   # the timeline's request is answered


def test_running_a_script_again_updates_the_viewer_with_a_delta():
    v = Viewer.from_script("cube(1) translatex(1);\nsphere(1);\ncone(1, 2) translatez(3);")
    sent = Sent(v)
    v._message(v, {"type": "ready"}, [])
    whole = v.last_bytes
    v.update_script("cube(1) translatex(2);\nsphere(1);\ncone(1, 2) translatez(3);")
    header, sections = sent.packets()[-1]
    assert header["type"] == "delta" and v.updates == 1 and v.error == ""
    assert v.last_bytes < whole / 4               # one moved instance, no geometry
    v.update_script("cube(1) translatex(;")
    assert "expected an expression" in v.error and v.updates == 1


def test_render_shows_inline(tmp_path):
    k = charli.loads("cube(1) rotatey({ 0 at 0 sec linear 90 at 1 sec });")
    result = k.render(str(tmp_path / "clip.mp4"), frames=range(0, 6), size=(64, 48))
    html = result._repr_html_()
    assert html.startswith('<video src="data:video/mp4;base64,') and "controls" in html
    still = k.render(str(tmp_path / "still.png"), frames=range(0, 1), size=(64, 48))
    assert still._repr_html_().startswith('<img src="data:image/png;base64,')


@pytest.fixture
def tour(tmp_path):
    """The tour notebook and the example it loads, laid out as in the repository."""
    (tmp_path / "examples" / "thesis").mkdir(parents=True)
    shutil.copy(ROOT / "examples" / "thesis" / "tree.charli", tmp_path / "examples" / "thesis")
    (tmp_path / "examples" / "notebooks").mkdir()
    shutil.copy(ROOT / "examples" / "notebooks" / "tour.ipynb", tmp_path / "examples" / "notebooks")
    return tmp_path / "examples" / "notebooks"


def test_the_tour_notebook_executes_and_makes_its_widgets(tour):
    from nbclient import NotebookClient

    nb = nbformat.read(tour / "tour.ipynb", as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tour)}},
                   store_widget_state=True).execute()
    state = nb.metadata["widgets"]["application/vnd.jupyter.widget-state+json"]["state"]
    viewers = {mid: s["state"] for mid, s in state.items() if s["model_name"] == "AnyModel"}
    shown = [o["data"][WIDGET]["model_id"] for c in nb.cells if c.cell_type == "code"
             for o in c.get("outputs", []) if WIDGET in o.get("data", {})]
    assert len(shown) == 4 and set(shown) <= set(viewers)
    tree, h, first, again = shown
    assert viewers[tree]["instances"] > 100 and viewers[h]["last"] == 72
    assert first == again, "running %%charli again keeps the same widget"
    assert viewers[again]["updates"] == 1 and viewers[again]["error"] == ""
    video = nb.cells[-1].outputs[0]["data"]["text/html"]
    assert video.startswith('<video src="data:video/mp4;base64,')
    assert (tour / "h.mp4").stat().st_size > 1000
