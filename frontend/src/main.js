// Charli Studio's page: the script editor and the viewport as two views of one scene description.
// The server holds the truth (the script's text, its kernel at the current frame); this page sends what
// the user does and shows what comes back. `window.charliStudio` exposes the parts to tests and the bench.
import { Channel } from "./socket.js";
import { Editor } from "./editor.js";
import { Viewport } from "./viewport.js";
import { Timeline } from "./timeline.js";
import { NumberSlider } from "./slider.js";
import { showOutline } from "./outline.js";
import { IncludedView } from "./included.js";
import { Posing } from "./pose.js";
import { CueMarkers } from "./cues.js";
import { Requests } from "./requests.js";

const $ = (id) => document.getElementById(id);
const state = { name: "", dirty: false, diagnostics: 0, connected: false, viewVersion: null, saveWanted: false,
  latency: [], awaiting: [], dragAnswers: [], poseOpen: false, cueOpen: false, received: {} };

// ------------------------------------------------------------------ the status line
// "info" news goes stale: the next edit of the text or the next news replaces it; errors stay until
// what caused them is gone
function status(text, kind = "info") {
  const el = $("status");
  el.textContent = text;
  el.dataset.kind = kind;
}
function clearNews() { if ($("status").dataset.kind === "info") status(""); }

function setDirty(dirty) {
  state.dirty = dirty;
  $("name").textContent = (dirty ? "● " : "") + state.name;
  document.title = `${dirty ? "● " : ""}${state.name} — Charli Studio`;
}

// ------------------------------------------------------------------ the parts
const editor = new Editor($("editor"), {
  onPush(msg) { channel.send(msg); },
  onLocal() {
    setDirty(true);
    clearNews();
  },
  onConfirmed(confirmed) { state.awaiting.push(...confirmed); },
  onChanges(changes) {
    const map = (pos, assoc) => changes.mapPos(pos, assoc);
    posing.mapSpan(map);
    if (cueTrack) { cueTrack.from = map(cueTrack.from, 1); cueTrack.to = map(cueTrack.to, -1); }
  },
  onSelection(from, to) {
    clearTimeout(state.cursorTimer);
    state.cursorTimer = setTimeout(() => requests.want("cursor", () => ({ type: "cursor", from, to })), 60);
  },
  onNumber(number) { slider.attach(number); },
  onAltDrag(number, phase, dx) { slider.dragBy(number, phase, dx); },
});
// an included file's definition, shown read-only beside the script (editable ones open with --allow-dir)
const included = new IncludedView($("included"), (name) => { channel.send({ type: "open", name }); included.hide(); });

const viewport = new Viewport($("viewport"), {
  onPick(origin, direction) { requests.want("pick", () => ({ type: "pick", origin, direction })); },
});
viewport.onCameraMode = (on) => { $("scene-camera").checked = on; };

const timeline = new Timeline({ play: $("play"), slider: $("scrub"), number: $("frame"), label: $("frames"),
  everyFrame: $("every-frame") }, (frame) => channel.send({ type: "frame", frame }));
viewport.onFrameDrawn = () => { timeline.drawn(); showRate(); measure(); };

// messages about places in the text go when the page's text is the server's and the scene shown is of it
const requests = new Requests((msg) => channel.send({ ...msg, version: editor.version }),
  () => state.connected && editor.inStep && state.viewVersion === editor.version);

// drags: one in flight at a time, the latest value wins
function sendDrag(msg) { requests.want("drag", () => msg); }
function dragAnswered() {
  if (!requests.inFlight("drag")) return;
  state.dragAnswers.push(performance.now());   // the page's count of drag updates (bench/studio.py)
  if (state.dragAnswers.length > 1000) state.dragAnswers.splice(0, 500);
  requests.done("drag");
}

const slider = new NumberSlider({ box: $("slider"), range: $("slider-range"), value: $("slider-value"), label: $("slider-label") }, {
  drag(number, value, text) { sendDrag({ type: "drag", from: number.from, to: number.to, value, text }); },
  release(number, text) {
    requests.drop("drag");   // the value released is the last: a drag still waiting is not sent
    channel.send({ type: "release", text });
    if (text !== number.text) editor.replace(number.from, number.to, text);
    status(`line ${number.line}: ${number.text} → ${text}`);
    editor.focus();   // the keys go back to the script, not into the slider
  },
});

const posing = new Posing(viewport, {
  request(mode, matrix, phase) {
    const t = posing.target;
    if (!t) return;
    timeline.pause();
    requests.want("pose", () => ({ type: "pose", mode, matrix, index: t.index, frame: t.frame, from: t.from, to: t.to,
      phase }));
  },
});
for (const b of document.querySelectorAll("#pose-modes button")) b.addEventListener("click", () => setPoseMode(b.dataset.mode));
function setPoseMode(mode) {
  posing.setMode(mode);
  for (const b of document.querySelectorAll("#pose-modes button")) b.setAttribute("aria-pressed", String(b.dataset.mode === mode));
}

let cueTrack = null;   // the interpolation the cursor is on: {from, to, cues}
const cues = new CueMarkers($("cues"), (index, time, phase) => {
  if (!cueTrack) return;
  requests.want("cue", () => ({ type: "cue", cue: index, time, frame: timeline.frame, from: cueTrack.from + 1,
    to: cueTrack.from + 1, phase }));
});

function showRate() {
  const t = viewport.stats.renderTimes;
  const now = performance.now();
  let n = 0;
  for (let k = t.length - 1; k >= 0 && now - t[k] < 1000; k--) n++;
  $("rate").textContent = timeline.playing ? `${n} frames/s · ${(viewport.stats.lastBytes / 1024).toFixed(1)} KB` : "";
}

// the page's own measure of an edit's latency: from the keystroke to the drawing of the first frame of a
// text that holds it (milliseconds, Date.now: the clock CodeMirror stamps transactions with)
function measure() {
  const v = viewport.version;
  if (v == null) return;
  const now = Date.now();
  while (state.awaiting.length && state.awaiting[0][0] <= v) {
    state.latency.push(now - state.awaiting.shift()[1]);
    if (state.latency.length > 500) state.latency.splice(0, 250);
  }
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
    if (state.reframeNext) { state.reframeNext = false; reframe(); }   // the scene of a new text
  },
  json(msg, bytes) {
    state.received[msg.type] = bytes;   // the size of the last message of each type (tests, the bench)
    const handler = handlers[msg.type];
    if (handler) handler(msg);
  },
});

const handlers = {
  init(msg) {
    state.name = msg.name;
    state.viewVersion = null;
    editor.names = msg.names || {};
    editor.start(msg.text, msg.version, msg.clientID);   // not an edit: nothing to undo
    setDirty(msg.dirty);
    const files = $("files");
    files.hidden = !msg.allowDir;
    files.replaceChildren(...(msg.scripts || []).map((n) => new Option(n, n, false, n === msg.name)));
  },
  updates(msg) {
    editor.receive(msg);
    requests.flush();
    if (state.saveWanted && editor.inStep) save();
  },
  refused(msg) { editor.refused(msg.reason); },
  reset(msg) {
    // the server's text: a reload (kept in the undo history, so Ctrl-Z brings the page's text back), or
    // after an edit it refused (that edit is dropped, with the undo history it would bring back)
    editor.reset(msg.text, msg.version, !msg.refused);
    state.awaiting.length = 0;
    if (msg.name && msg.name !== state.name) included.hide();   // another script opened
    if (msg.name) state.name = msg.name;
    setDirty(msg.dirty);
    status(msg.reason || "reloaded", msg.refused ? "error" : "info");
    hideDialog();
    requests.reset();
  },
  loaded(msg) {
    state.viewVersion = msg.version;
    if (msg.version === editor.version && editor.inStep) { editor.diagnose([]); state.diagnostics = 0; }
    showOutline($("outline-list"), msg.outline, (from, to, entry) => {
      editor.select(from, to);
      editor.focus();
      if (entry.file) {   // show the definition in its own file, beside the include
        state.includedSpan = [entry.fileFrom, entry.fileTo];
        channel.send({ type: "include", file: entry.file });
      }
    });
    if (msg.frames) { state.frames = msg.frames; showRange(); }
    setDirty(msg.dirty || !editor.inStep);
    const el = $("status");
    if (el.dataset.kind === "error" && state.diagnostics === 0 && /^\d+ error/.test(el.textContent)) status("ok");
    if (el.textContent === "connected") status("ok");
    const sel = editor.view.state.selection.main;   // the highlight and the cues, for the new scene
    requests.want("cursor", () => ({ type: "cursor", from: sel.from, to: sel.to }));
    requests.flush();
    state.reframeNext = true;
  },
  diagnostics(msg) {
    dragAnswered();
    if (msg.frame !== undefined) timeline.arrived(msg.frame);
    else state.viewVersion = null;   // the text did not parse: the scene shown is of an older text
    if (msg.version !== editor.version || !editor.inStep) return;   // a newer text is on its way
    editor.diagnose(msg.items);
    state.diagnostics = msg.items.length;
    const d = msg.items[0];
    status(`${msg.items.length} error${msg.items.length === 1 ? "" : "s"}: ${d.line ?? "?"}:${d.column ?? "?"}: ${d.message}`, "error");
  },
  included(msg) {
    included.names = editor.names;
    const [from, to] = state.includedSpan || [0, 0];
    included.show(msg, from, to);
  },
  frames(msg) { state.frames = { first: msg.first, last: msg.last, fps: msg.fps }; showRange(); },
  framing(msg) {
    viewport.stats.framingAnswers += 1;
    // an answer to a request made before the user last moved the camera is theirs to drop (a framing
    // over a long animation takes a while); the framing the server sends with a new scene has no `ask`
    if (msg.ask !== undefined && msg.ask !== framingAsked) return;
    if (!(viewport.useSceneCamera && viewport.sceneCamera)) viewport.setFraming(msg);
    viewport.stats.framings += 1;   // (applied)
  },
  picked(msg) {
    requests.done("pick");
    if (!msg.hit) { viewport.highlightStatements([]); posing.select(null); status("nothing there"); return; }
    editor.select(msg.hit.from, msg.hit.to);
    viewport.highlightStatements(msg.hit.statements);
    posing.select(msg.hit);
    const many = msg.hit.count > 1 ? ` (its statement makes ${msg.hit.count} instances: posing it moves them all)` : "";
    status((msg.hit.path ? `picked ${msg.hit.path}` : "picked") + many);
  },
  highlight(msg) {
    requests.done("cursor");
    viewport.highlightStatements(msg.statements);
    cueTrack = msg.cues;
    cues.show(msg.cues);
    showRange();
  },
  proposal(msg) {
    // a drag of the gizmo or of a cue marker is one undo step: the first edit it makes starts a new step
    // and the one answering its end closes it; those between join the step however slowly they come
    // (CodeMirror's history joins `input.type.compose` edits to the one before them whatever the delay)
    const open = msg.of === "pose" ? "poseOpen" : "cueOpen";
    const first = !state[open], end = msg.phase === "end";
    const isolate = first && end ? "full" : first ? "before" : end ? "after" : null;
    const userEvent = first ? `input.${msg.of}` : "input.type.compose";
    if (editor.propose(msg.changes, msg.version, { userEvent, isolate })) {
      state[open] = msg.phase !== "end";
      status(msg.message);
    }
    requests.done(msg.of);
  },
  stale(msg) { requests.stale(msg.of); if (msg.of === "drag") dragAnswered(); },
  saved(msg) {
    setDirty(msg.version !== editor.version || !editor.inStep);
    status(msg.backup ? `saved ${state.name} (the previous version is ${msg.backup})` : `saved ${state.name}`);
  },
  conflict(msg) { ask(`${msg.message}. Your edits are still here.`); },
  "disk-changed"(msg) { ask(`${msg.message}.`); },
  error(msg) {
    dragAnswered();
    if (msg.of) requests.done(msg.of);
    status(msg.message, "error");
  },
  notice(msg) { status(msg.message); },
};

// the timeline: the animation's frames, and as far as the cues shown reach (a cue timed by a variable
// is not counted in the animation's length, charli.render.loop.animation_frames, but can be dragged)
function showRange() {
  const f = state.frames;
  if (!f) return;
  const times = (cueTrack?.cues || []).map((c) => c.time).filter((t) => t !== null);
  const last = Math.max(f.last, ...times.map((t) => Math.ceil(t * f.fps - 1e-6)));
  const range = { ...f, last };
  timeline.setRange(range);
  cues.setRange(range);
}

// ------------------------------------------------------------------ the view follows the scene
function reframe() {
  // the automatic framing follows a scene whose text grew it out of the picture (until the user moves
  // the camera; playing does not move it, nor posing: the user is looking at what they pose)
  if (!viewport.auto || (viewport.useSceneCamera && viewport.sceneCamera) || posing.target) return;
  if (viewport.cutOff()) askFraming();
}

// the number of the last framing asked for; the user moving the camera withdraws it
let framingAsks = 0, framingAsked = 0;
function askFraming() {
  framingAsked = ++framingAsks;
  channel.send({ type: "framing", aspect: viewport.aspect, ask: framingAsked });
}
viewport.onUserMove = () => { framingAsked = 0; };

// ------------------------------------------------------------------ saving and conflicts
function save() {
  if (!editor.inStep) { state.saveWanted = true; status("saving…"); return; }   // once the server has every edit
  state.saveWanted = false;
  channel.send({ type: "save" });
  status("saving…");
}

function ask(message) {
  $("dialog-message").textContent = message;
  $("dialog").hidden = false;
  status("the script changed on disk: choose in the dialog", "error");
}
function hideDialog() { $("dialog").hidden = true; }

for (const [id, action] of [["resolve-reload", "reload"], ["resolve-keep", "keep-both"], ["resolve-overwrite", "overwrite"]]) {
  $(id).addEventListener("click", () => { channel.send({ type: "resolve", action }); hideDialog(); status(""); editor.focus(); });
}
$("resolve-later").addEventListener("click", () => { hideDialog(); status("unsaved: the script on disk changed", "error"); editor.focus(); });
$("save").addEventListener("click", () => { save(); editor.focus(); });
$("wrap").addEventListener("change", (ev) => { editor.setWrap(ev.target.checked); editor.focus(); });
$("scene-camera").addEventListener("change", (ev) => viewport.setSceneCamera(ev.target.checked));
$("frame-all").addEventListener("click", () => {
  viewport.setSceneCamera(false); $("scene-camera").checked = false;
  askFraming();
});
$("files").addEventListener("change", (ev) => channel.send({ type: "open", name: ev.target.value }));
window.addEventListener("keydown", (ev) => {
  if ((ev.ctrlKey || ev.metaKey) && ev.key === "s") { ev.preventDefault(); save(); return; }
  if (ev.target.closest?.(".cm-editor, input, select")) return;   // the pose keys are for the viewport
  const mode = { w: "translate", e: "rotate", r: "scale" }[ev.key];
  if (mode && !ev.ctrlKey && !ev.metaKey && !ev.altKey) setPoseMode(mode);
  if (ev.key === "Escape") { posing.select(null); viewport.highlightStatements([]); }
});
window.addEventListener("beforeunload", (ev) => { if (state.dirty) { ev.preventDefault(); ev.returnValue = ""; } });

window.charliStudio = { editor, viewport, timeline, channel, slider, state, posing, cues, requests, included };
