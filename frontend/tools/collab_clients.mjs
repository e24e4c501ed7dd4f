// Simulated pages for tests/studio/test_collab.py: each a CodeMirror state with the page's collab code
// (src/collab.js), driven over stdin/stdout, one JSON command a line, one JSON answer a line. The test
// plays the network (it delivers each message when it chooses) and the server (charli/studio/collab.py).
import { createInterface } from "node:readline";
import { EditorState } from "@codemirror/state";
import { Sync, collabAt, getSyncedVersion, resetState, sendableUpdates } from "../src/collab.js";

const TOKEN = /\[[^\]]*\]/g;
let clients = new Map();

class Page {
  constructor(text, version, clientID) {
    this.clientID = clientID;
    this.extensions = (v) => [collabAt(v, clientID)];
    this.state = EditorState.create({ doc: text, extensions: this.extensions(version) });
    this.sync = new Sync();
    this.made = [];   // the tokens of the edits not yet confirmed, in order (null for a deletion)
  }

  // positions not inside a token: where an insertion keeps every token whole
  boundaries() {
    const text = this.state.doc.toString(), inside = new Set();
    for (const m of text.matchAll(TOKEN)) for (let k = m.index + 1; k < m.index + m[0].length; k++) inside.add(k);
    const out = [];
    for (let k = 0; k <= text.length; k++) if (!inside.has(k)) out.push(k);
    return out;
  }

  edit({ kind, at, size, token }) {
    const text = this.state.doc.toString();
    if (kind === "insert") {
      const b = this.boundaries();
      const pos = b[Math.min(b.length - 1, Math.floor(at * b.length))];
      this.apply({ from: pos, insert: token }, token);
      return;
    }
    // a deletion of filler only (dots): a run of them from a boundary
    const fill = [];
    for (let k = 0; k < text.length; k++) if (text[k] === ".") fill.push(k);
    if (!fill.length) return;
    const from = fill[Math.min(fill.length - 1, Math.floor(at * fill.length))];
    let to = from;
    while (to < text.length && text[to] === "." && to - from < size) to++;
    this.apply({ from, to }, null);
  }

  apply(changes, token) {
    this.state = this.state.update({ changes }).state;
    this.made.push(token);
  }

  receive(msg) {
    if (msg.type === "updates") {
      const { transaction, confirmed } = this.sync.receive(this.state, msg);
      if (transaction) this.state = transaction.state;
      return this.made.splice(0, confirmed.length).filter((t) => t !== null);
    }
    if (msg.type === "refused") { this.sync.refused(msg.reason); return []; }
    if (msg.type === "reset") {
      this.state = resetState(this.state, msg.text, msg.version, { extensions: this.extensions, keepHistory: false });
      this.sync = new Sync();
      this.made = [];
      return [];
    }
    throw new Error(`a page does not expect ${msg.type}`);
  }

  outbox() {
    const msg = this.sync.push(this.state);
    return msg ? [msg] : [];
  }
}

const rl = createInterface({ input: process.stdin });
rl.on("line", (line) => {
  const cmd = JSON.parse(line);
  let answer = {};
  try {
    if (cmd.op === "reset") clients = new Map();
    else if (cmd.op === "client") clients.set(cmd.id, new Page(cmd.text, cmd.version, cmd.clientID));
    else {
      const page = clients.get(cmd.id);
      if (cmd.op === "edit") { page.edit(cmd); answer = { out: page.outbox() }; }
      else if (cmd.op === "deliver") { const acked = page.receive(cmd.msg); answer = { out: page.outbox(), acked }; }
      else if (cmd.op === "state") {
        answer = { text: page.state.doc.toString(), version: getSyncedVersion(page.state),
          unconfirmed: sendableUpdates(page.state).length, inFlight: page.sync.inFlight };
      }
    }
  } catch (err) {
    answer = { error: String(err.stack || err) };
  }
  process.stdout.write(JSON.stringify(answer) + "\n");
});
