// The page's side of the edit stream (src/collab.js) against an authority written here as the server's is
// (charli/studio/collab.py): pushes refused when behind, updates delivered in order, rebasing.
import { test } from "node:test";
import assert from "node:assert/strict";
import { ChangeSet, EditorState } from "@codemirror/state";
import { history, historyField, undo } from "@codemirror/commands";
import { Sync, collabAt, getSyncedVersion, resetState, sendableUpdates } from "../src/collab.js";

class Authority {
  constructor(text) { this.doc = EditorState.create({ doc: text }).doc; this.updates = []; }
  push(msg) {
    if (msg.version !== this.updates.length) return { type: "refused", reason: "behind", version: this.updates.length };
    for (const u of msg.updates) {
      const state = EditorState.create({ doc: this.doc });
      this.doc = state.update({ changes: ChangeSet.fromJSON(u.changes) }).state.doc;
      this.updates.push(u);
    }
    return null;
  }
  since(version) { return { type: "updates", version, updates: this.updates.slice(version) }; }
}

class Page {
  constructor(text, id) {
    this.state = EditorState.create({ doc: text, extensions: [collabAt(0, id)] });
    this.sync = new Sync();
    this.seen = 0;
  }
  edit(changes) { this.state = this.state.update({ changes }).state; }
  push() { return this.sync.push(this.state); }
  hear(server) {   // the updates the page lacks, as its connection's feed sends them
    const msg = server.since(this.seen);
    this.seen = server.updates.length;
    if (!msg.updates.length) return [];
    const { transaction, confirmed } = this.sync.receive(this.state, msg);
    if (transaction) this.state = transaction.state;
    return confirmed;
  }
  get text() { return this.state.doc.toString(); }
}

test("a push based on an old version is refused, rebased over what it lacked, and pushed again", () => {
  const server = new Authority("cube(1); cube(2);");
  const a = new Page(server.doc.toString(), "a"), b = new Page(server.doc.toString(), "b");
  b.edit({ from: 14, to: 15, insert: "4" });                 // B: 2 -> 4
  assert.equal(server.push(b.push()), null);
  a.edit({ from: 5, to: 6, insert: "3" });                   // A, not knowing: 1 -> 3
  const sent = a.push();
  assert.equal(sent.version, 0);                             // the version A was given, not a guess
  assert.deepEqual(server.push(sent), { type: "refused", reason: "behind", version: 1 });
  a.sync.refused("behind");
  a.edit({ from: a.text.length, insert: " sphere(1);" });    // and goes on typing
  a.hear(server);                                            // B's edit comes in, A's are rebased over it
  assert.equal(a.text, "cube(3); cube(4); sphere(1);");
  const again = a.push();
  assert.equal(again.version, 1);
  assert.equal(again.updates.length, 2);
  assert.equal(server.push(again), null);
  const confirmed = a.hear(server);                          // A's own, back: acknowledged
  assert.equal(confirmed.length, 2);
  assert.deepEqual(confirmed.map(([v]) => v), [2, 3]);
  assert.equal(sendableUpdates(a.state).length, 0);
  b.hear(server);
  assert.equal(b.text, server.doc.toString());
  assert.equal(a.text, server.doc.toString());
  assert.equal(getSyncedVersion(a.state), 3);
});

test("one push in flight: later edits wait for its answer", () => {
  const server = new Authority("x");
  const a = new Page("x", "a");
  a.edit({ from: 1, insert: "1" });
  const first = a.push();
  a.edit({ from: 2, insert: "2" });
  assert.equal(a.push(), null);
  server.push(first);
  a.hear(server);
  const second = a.push();
  assert.equal(second.version, 1);
  assert.equal(second.updates.length, 1);
});

test("a refusal for good stops pushing until a reset starts a new stream", () => {
  const a = new Page("x", "a");
  a.edit({ from: 1, insert: "y" });
  a.push();
  a.sync.refused("the script would be larger than 16 MB");
  a.edit({ from: 2, insert: "z" });
  assert.equal(a.push(), null);
});

test("a message of an older stream is ignored", () => {
  const a = new Page("x", "a");
  const { transaction, confirmed } = a.sync.receive(a.state, { type: "updates", version: 5, updates: [] });
  assert.equal(transaction, null);
  assert.deepEqual(confirmed, []);
});

test("a reset takes the server's text and version, and keeps the undo history when asked", () => {
  const extensions = (v) => [history(), collabAt(v, "a")];
  let state = EditorState.create({ doc: "cube(1);", extensions: extensions(0) });
  state = state.update({ changes: { from: 8, insert: " sphere(1);" } }).state;   // an edit of the page's
  const kept = resetState(state, "cone(1, 2);", 7, { extensions, historyField, keepHistory: true });
  assert.equal(kept.doc.toString(), "cone(1, 2);");
  assert.equal(getSyncedVersion(kept), 7);
  assert.equal(sendableUpdates(kept).length, 0);             // the page's edit is not sent over the reset
  let undone = kept;
  undo({ state: kept, dispatch: (tr) => { undone = tr.state; } });
  assert.equal(undone.doc.toString(), "cube(1); sphere(1);"); // Ctrl-Z brings the page's text back
  assert.equal(sendableUpdates(undone).length, 1);           // as a new edit, based on version 7
  const fresh = resetState(state, "cone(1, 2);", 7, { extensions, historyField, keepHistory: false });
  assert.equal(undo({ state: fresh, dispatch: () => {} }), false);   // nothing to undo
});
