// The cues of the interpolation under the cursor, as markers on the timeline.
//
// The server sends each cue's time and how it can be moved: a cue whose time is a number, or an
// expression of a variable (moving the cue changes the variable: cues relative to other cues, the
// Symbolics system of thesis §2.4.1), or one that cannot be moved. Dragging a marker asks for the edit
// that puts the cue at the time under the pointer, one request in flight; the page applies it to its
// text as the user's own edit, so it is undone with Ctrl-Z.

// the x of a time (seconds) on a timeline of frames first..last at fps, `width` pixels wide, and back
export function xOfTime(t, { first, last, fps }, width) {
  const span = Math.max(1, last - first);
  return ((t * fps - first) / span) * width;
}
export function timeOfX(x, { first, last, fps }, width) {
  const span = Math.max(1, last - first);
  const frame = first + Math.max(0, Math.min(1, x / Math.max(1, width))) * span;
  return Math.round(frame) / fps;   // cues land on frames
}

export class CueMarkers {
  // box: the element over the timeline's slider; request(cueIndex, seconds, phase) asks to move a cue
  constructor(box, request) {
    this.box = box;
    this.request = request;
    this.range = { first: 0, last: 0, fps: 24 };
    this.track = null;   // {from, to, cues: [{index, time, unit, kind, variable}]}
  }

  setRange(range) {
    const same = range.first === this.range.first && range.last === this.range.last && range.fps === this.range.fps;
    this.range = range;
    if (!same && !this.dragging) this.draw();   // (a marker being dragged stays the element under the pointer)
  }

  show(track) {
    if (this.dragging) return;   // the cues under the pointer stay until it is released
    this.track = track;
    this.draw();
  }

  draw() {
    this.box.replaceChildren();
    const track = this.track;
    this.box.hidden = !track;
    if (!track) return;
    const width = this.box.clientWidth;
    for (const cue of track.cues) {
      if (cue.time === null) continue;
      const el = document.createElement("span");
      el.className = `cue cue-${cue.kind}`;
      el.style.left = `${xOfTime(cue.time, this.range, width)}px`;
      el.dataset.index = String(cue.index);
      el.title = cue.kind === "fixed" ? `cue ${cue.index + 1}: its time cannot be moved here`
        : cue.kind === "variable" ? `cue ${cue.index + 1}: drag to move it (changes ${cue.variable})`
          : `cue ${cue.index + 1}: drag to move it`;
      if (cue.kind !== "fixed") el.addEventListener("pointerdown", (ev) => this.grab(ev, el, cue));
      this.box.append(el);
    }
  }

  grab(ev, el, cue) {
    ev.preventDefault();
    ev.stopPropagation();
    this.dragging = true;
    // the timeline as it was when grabbed: moving a cue may change the animation's length (and so the
    // timeline's range) as it goes, which must not move the times under the pointer
    const rect = this.box.getBoundingClientRect(), range = { ...this.range };
    let phase = "start";
    const at = (e) => timeOfX(e.clientX - rect.left, range, rect.width);
    const move = (e) => {
      const t = at(e);
      el.style.left = `${xOfTime(t, range, rect.width)}px`;
      if (t !== cue.time) { cue.time = t; this.request(cue.index, t, phase); phase = "move"; }
    };
    const up = (e) => {
      window.removeEventListener("pointermove", move);
      window.removeEventListener("pointerup", up);
      move(e);
      this.dragging = false;
      this.request(cue.index, cue.time, "end");
      this.draw();
    };
    window.addEventListener("pointermove", move);
    window.addEventListener("pointerup", up);
  }
}
