// The timeline: play, pause, scrub and the frame number. Playing asks the server for the frame of the
// moment (real time, at the scene's frame rate), or with "every frame" for each next frame as soon as
// the previous one is drawn; one request is in flight at a time, so a slow frame is skipped, not queued.
export class Timeline {
  constructor({ play, slider, number, label, everyFrame }, request) {
    this.el = { play, slider, number, label, everyFrame };
    this.request = request;      // request(frame): ask the server for a frame
    this.first = 0; this.last = 0; this.fps = 24;
    this.frame = 0; this.playing = false; this.inFlight = false; this.wanted = null;
    play.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
    slider.addEventListener("input", () => { this.pause(); this.go(Number(slider.value)); });
    number.addEventListener("change", () => { this.pause(); this.go(Math.round(Number(number.value) || 0)); });
  }

  setRange({ first, last, fps }) {
    this.first = first; this.last = Math.max(first, last); this.fps = fps;
    this.el.slider.min = String(first); this.el.slider.max = String(this.last);
    this.el.label.textContent = `${first}–${this.last} @ ${fps} fps`;
  }

  go(frame) {
    // one request in flight; a later wish replaces an earlier one
    this.wanted = frame;
    if (!this.inFlight) this.flush();
  }

  flush() {
    if (this.wanted === null) return;
    const f = this.wanted;
    this.wanted = null;
    this.inFlight = true;
    this.request(f);
  }

  // a frame arrived and was applied
  arrived(frame) {
    this.inFlight = false;
    this.frame = frame;
    this.el.slider.value = String(frame);
    this.el.number.value = String(frame);
    if (this.wanted !== null) this.flush();
  }

  // the frame was drawn: while playing, ask for the next
  drawn() {
    if (this.playing && !this.inFlight && this.wanted === null) this.go(this.next());
  }

  next() {
    const span = this.last - this.first + 1;
    if (this.el.everyFrame.checked) return this.frame >= this.last ? this.first : this.frame + 1;
    const elapsed = (performance.now() - this.t0) / 1000;
    let f = this.first + Math.floor(elapsed * this.fps) % span;
    if (f === this.frame) { this.waitForTick(); return null; }
    return f;
  }

  waitForTick() {
    setTimeout(() => this.drawn(), Math.max(1, 1000 / this.fps / 4));
  }

  play() {
    if (this.last <= this.first) return;
    this.playing = true;
    this.el.play.textContent = "❚❚";
    this.el.play.title = "Pause";
    this.t0 = performance.now() - ((this.frame - this.first) / this.fps) * 1000;
    this.startedAt = performance.now(); this.startFrames = 0;
    this.drawn();
  }

  pause() {
    this.playing = false;
    this.el.play.textContent = "▶";
    this.el.play.title = "Play";
  }
}
