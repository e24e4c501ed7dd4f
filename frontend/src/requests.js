// Requests about places in the text (a cursor, a pick, a drag, a pose, a cue moved): each names a
// position in the text at the page's synced version, so each is sent only when the page's text is the
// server's (no edit of its own unconfirmed) and the scene shown is of that text; until then the latest
// of each kind waits. One of each kind is in flight at a time: the next waits for its answer (`done`);
// one answered as stale (the server's scene moved on meanwhile) is asked again when the page is in step.
export class Requests {
  // send(msg) sends; ready() says whether the page is in step
  constructor(send, ready) {
    this.sendMsg = send;
    this.ready = ready;
    this.pending = new Map();   // kind -> build() making the message
    this.sent = new Map();      // kind -> build() of the request in flight
    this.onSent = new Map();
  }

  // want a request: `build()` makes the message when it goes; a later want of the kind replaces it
  want(kind, build, onSent = null) {
    this.pending.set(kind, build);
    if (onSent) this.onSent.set(kind, onSent);
    this.flush();
  }

  drop(kind) { this.pending.delete(kind); }

  // the answer to the request of a kind came: the next may go
  done(kind) {
    this.sent.delete(kind);
    this.flush();
  }

  // the request of a kind was made on a text the server's scene no longer shows: ask again
  stale(kind) {
    const build = this.sent.get(kind);
    this.sent.delete(kind);
    if (build && !this.pending.has(kind)) this.pending.set(kind, build);
  }

  inFlight(kind) { return this.sent.has(kind); }

  flush() {
    if (!this.ready()) return;
    for (const [kind, build] of [...this.pending]) {
      if (this.sent.has(kind)) continue;
      this.pending.delete(kind);
      this.sent.set(kind, build);
      this.sendMsg(build());
      this.onSent.get(kind)?.();
    }
  }

  // forget everything in flight (a new connection)
  reset() { this.pending.clear(); this.sent.clear(); }
}
