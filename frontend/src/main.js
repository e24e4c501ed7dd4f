// Charli Studio's page: the script editor and the viewport as two views of one scene description.
// The server holds the truth (the script's text, its kernel at the current frame); this page sends what
// the user does and shows what comes back. `window.charliStudio` exposes the parts to tests and the bench.
import { Channel } from "./socket.js";
import { Editor } from "./editor.js";
import { Viewport } from "./viewport.js";
import { Timeline } from "./timeline.js";
import { NumberSlider } from "./slider.js";
import { showOutline } from "./outline.js";

const $ = (id) => document.getElementById(id);
const state = { name: "", dirty: false, diagnostics: 0, connected: false };

function status(text, kind = "") {
  const el = $("status");
  el.textContent = text;
  el.dataset.kind = kind;
}

function setDirty(dirty) {
  state.dirty = dirty;
  $("name").textContent = (dirty ? "● " : "") + state.name;
  document.title = `${dirty ? "● " : ""}${state.name} — Charli Studio`;
}

// ------------------------------------------------------------------ the parts
const editor = new Editor($("editor"), {
  onEdit(changes, length, base) {
    channel.send({ type: "edit", version: base, changes, length });
    setDirty(true);
  },
  onSelection(from, to) {
    clearTimeout(state.cursorTimer);
    state.cursorTimer = setTimeout(() => channel.send({ type: "cursor", from, to }), 60);
  },
  onNumber(number) { slider.attach(number); },
  onAltDrag(number, phase, dx) { slider.dragBy(number, phase, dx); },
});

const viewport = new Viewport($("viewport"), {
  onPick(origin, direction) { channel.send({ type: "pick", origin, direction }); },
});
viewport.onCameraMode = (on) => { $("scene-camera").checked = on; };

const timeline = new Timeline({ play: $("play"), slider: $("scrub"), number: $("frame"), label: $("frames"),
  everyFrame: $("every-frame") }, (frame) => channel.send({ type: "frame", frame }));
viewport.onFrameDrawn = () => { timeline.drawn(); showRate(); };

// drags: one in flight at a time, the latest value wins
const drag = { inFlight: false, wanted: null };
function sendDrag(msg) { drag.wanted = msg; if (!drag.inFlight) flushDrag(); }
function flushDrag() {
  if (!drag.wanted) return;
  channel.send(drag.wanted);
  drag.wanted = null;
  drag.inFlight = true;
}
function dragAnswered() { if (drag.inFlight) { drag.inFlight = false; flushDrag(); } }

const slider = new NumberSlider({ box: $("slider"), range: $("slider-range"), value: $("slider-value"), label: $("slider-label") }, {
  drag(number, value, text) { sendDrag({ type: "drag", from: number.from, to: number.to, value, text }); },
  release(number, text) {
    if (drag.wanted) { channel.send(drag.wanted); drag.wanted = null; }
    channel.send({ type: "release" });
    if (text !== number.text) editor.replace(number.from, number.to, text);
  },
});

function showRate() {
  const t = viewport.stats.renderTimes;
  const now = performance.now();
  let n = 0;
  for (let k = t.length - 1; k >= 0 && now - t[k] < 1000; k--) n++;
  $("rate").textContent = timeline.playing ? `${n} frames/s · ${(viewport.stats.lastBytes / 1024).toFixed(1)} KB` : "";
}

// ------------------------------------------------------------------ the connection
const channel = new Channel({
  open() {
    state.connected = true;
    channel.send({ type: "hello", aspect: viewport.aspect });
    status("connected");
  },
  close(reason) {
    state.connected = false;
    timeline.pause();
    status(`disconnected: ${reason}`, "error");
  },
  packet(p, bytes) {
    viewport.apply(p, bytes);
    timeline.arrived(p.header.frame);
    dragAnswered();
  },
  json(msg) {
    const handler = handlers[msg.type];
    if (handler) handler(msg);
  },
});

const handlers = {
  init(msg) {
    state.name = msg.name;
    editor.setNames(msg.names || {});
    editor.setText(msg.text, msg.version);
    setDirty(msg.dirty);
    const files = $("files");
    files.hidden = !msg.allowDir;
    files.replaceChildren(...(msg.scripts || []).map((n) => new Option(n, n, false, n === msg.name)));
  },
  loaded(msg) {
    if (msg.version === editor.version) { editor.showDiagnostics([]); state.diagnostics = 0; }
    showOutline($("outline-list"), msg.outline, (from, to) => { editor.select(from, to); editor.view.focus(); });
    timeline.setRange(msg.frames);
    setDirty(msg.dirty);
    const el = $("status");
    if (el.dataset.kind === "error" || el.textContent === "connected") status("ok");   // keep other news
  },
  diagnostics(msg) {
    dragAnswered();
    if (msg.frame !== undefined) timeline.arrived(msg.frame);
    if (msg.version !== editor.version) return;   // a newer text is on its way
    editor.showDiagnostics(msg.items);
    state.diagnostics = msg.items.length;
    const d = msg.items[0];
    status(`${msg.items.length} error${msg.items.length === 1 ? "" : "s"}: ${d.line ?? "?"}:${d.column ?? "?"}: ${d.message}`, "error");
  },
  framing(msg) { if (!(viewport.useSceneCamera && viewport.sceneCamera)) viewport.setFraming(msg); },
  picked(msg) {
    if (!msg.hit) { viewport.highlight([]); status("nothing there"); return; }
    editor.select(msg.hit.from, msg.hit.to);
    viewport.highlight(msg.hit.instances);
    status(msg.hit.path ? `picked ${msg.hit.path}` : "picked");
  },
  highlight(msg) { viewport.highlight(msg.ids); },
  saved(msg) {
    setDirty(false);
    status(msg.backup ? `saved ${state.name} (the previous version is ${msg.backup})` : `saved ${state.name}`);
  },
  conflict(msg) {
    ask(`${msg.message}. Your edits are still here.`, true);
  },
  "disk-changed"(msg) {
    ask(`${msg.message}.`, true);
  },
  reload(msg) {
    if (msg.name) { state.name = msg.name; }
    editor.setText(msg.text, msg.version);
    setDirty(false);
    hideDialog();
    status(msg.reason || "reloaded");
  },
  text(msg) { editor.setText(msg.text, msg.version); },
  resync(msg) { editor.setText(msg.text, msg.version); status("the editor was out of step with the server: it now shows the server's text", "error"); },
  version(msg) { editor.version = msg.version; },
  error(msg) { dragAnswered(); status(msg.message, "error"); },
  notice(msg) { status(msg.message); },
};

// ------------------------------------------------------------------ saving and conflicts
function save() {
  channel.send({ type: "save", version: editor.version });
  status("saving…");
}

function ask(message) {
  $("dialog-message").textContent = message;
  $("dialog").hidden = false;
}
function hideDialog() { $("dialog").hidden = true; }

for (const [id, action] of [["resolve-reload", "reload"], ["resolve-keep", "keep-both"], ["resolve-overwrite", "overwrite"]]) {
  $(id).addEventListener("click", () => { channel.send({ type: "resolve", action }); hideDialog(); });
}
$("resolve-later").addEventListener("click", hideDialog);
$("save").addEventListener("click", save);
$("scene-camera").addEventListener("change", (ev) => viewport.setSceneCamera(ev.target.checked));
$("frame-all").addEventListener("click", () => {
  viewport.setSceneCamera(false); $("scene-camera").checked = false;
  channel.send({ type: "framing", aspect: viewport.aspect });
});
$("files").addEventListener("change", (ev) => channel.send({ type: "open", name: ev.target.value }));
window.addEventListener("keydown", (ev) => {
  if ((ev.ctrlKey || ev.metaKey) && ev.key === "s") { ev.preventDefault(); save(); }
});
window.addEventListener("beforeunload", (ev) => { if (state.dirty) { ev.preventDefault(); ev.returnValue = ""; } });

window.charliStudio = { editor, viewport, timeline, channel, slider, state };
