// The timeline: play, pause, scrub and the frame number. Playing asks the server for the frame of the
// moment (real time, at the scene's frame rate; one request in flight, so a slow frame is skipped, not
// queued), or with "every frame" for each next frame in turn, two requests ahead, so that the server
// computes the next frame while the page draws this one.
const AHEAD = 2;

export class Timeline {
  constructor({ play, slider, number, label, everyFrame }, request) {
    this.el = { play, slider, number, label, everyFrame };
    this.request = request;      // request(frame): ask the server for a frame
    this.first = 0; this.last = 0; this.fps = 24;
    this.frame = 0; this.playing = false; this.inFlight = 0; this.wanted = null; this.requested = 0;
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
    // scrubbing: one request in flight; a later wish replaces an earlier one
    this.wanted = frame;
    if (this.inFlight === 0) this.flush();
  }

  flush() {
    if (this.wanted === null) return;
    const f = this.wanted;
    this.wanted = null;
    this.send(f);
  }

  send(frame) {
    this.inFlight += 1;
    this.requested = frame;
    this.request(frame);
  }

  // a frame arrived and was applied
  arrived(frame) {
    this.inFlight = Math.max(0, this.inFlight - 1);
    this.frame = frame;
    this.el.slider.value = String(frame);
    this.el.number.value = String(frame);
    if (this.wanted !== null && this.inFlight === 0) this.flush();
  }

  // a frame was drawn: while playing, ask for what comes next
  drawn() {
    if (!this.playing || this.wanted !== null) return;
    if (this.el.everyFrame.checked) {
      while (this.inFlight < AHEAD) this.send(this.requested >= this.last ? this.first : this.requested + 1);
    } else if (this.inFlight === 0) {
      const f = this.next();
      if (f !== null) this.send(f);
    }
  }

  next() {
    // the frame of the moment, or null (and a wait) while that is the one shown
    const span = this.last - this.first + 1;
    const elapsed = (performance.now() - this.t0) / 1000;
    const f = this.first + Math.floor(elapsed * this.fps) % span;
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
    this.requested = this.frame;
    this.drawn();
  }

  pause() {
    this.playing = false;
    this.el.play.textContent = "▶";
    this.el.play.title = "Play";
  }
}
