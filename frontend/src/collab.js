// The page's side of the edit stream (charli/studio/collab.py is the server's): CodeMirror's collab model.
//
// Local edits are kept by @codemirror/collab as unconfirmed updates and pushed, one push in flight at a
// time, based on the version of the last text the server sent: the page never guesses a version. The
// server's `updates` messages bring in the other pages' edits, rebasing the unconfirmed ones over them
// (receiveUpdates), and confirm this page's own (their acknowledgement). A push refused as behind is
// sent again once the updates it lacked have arrived and it has been rebased. A `reset` (the text
// replaced from outside, or a push the server could not apply) makes a new editor state at the
// server's text and version: the edits it could not take are dropped from the stream, and kept in the
// undo history (the reset is one undoable step, so Ctrl-Z brings the page's text back as a new edit).
// No DOM here: tests run it under Node (frontend/test/collab.test.js, tests/studio/test_collab.py).
import { ChangeSet, EditorState, Transaction } from "@codemirror/state";
import { collab, getClientID, getSyncedVersion, receiveUpdates, sendableUpdates } from "@codemirror/collab";

export { getSyncedVersion, sendableUpdates };

// the collab extension for a page (its client id is the server's) starting at a version
export function collabAt(version, clientID) {
  return collab({ startVersion: version, clientID });
}

export class Sync {
  constructor() {
    this.inFlight = 0;   // updates pushed and neither confirmed nor refused yet
  }

  // the push for a state's unconfirmed updates, or null (nothing to send, or a push in flight)
  push(state) {
    if (this.inFlight || this.stopped) return null;
    const updates = sendableUpdates(state);
    if (!updates.length) return null;
    this.inFlight = updates.length;
    return {
      type: "push", version: getSyncedVersion(state),
      updates: updates.map((u) => ({ clientID: u.clientID, changes: u.changes.toJSON() })),
    };
  }

  // {transaction, confirmed}: the transaction that applies an `updates` message to a state (null when
  // the message is not the next one: of an older stream, before a reset), and [version, time] of each
  // of this page's edits it confirmed (the server's version that holds it, and when it was made)
  receive(state, msg) {
    if (msg.version !== getSyncedVersion(state)) return { transaction: null, confirmed: [] };
    const mine = getClientID(state);
    const unconfirmed = sendableUpdates(state);
    const confirmed = [];
    const updates = msg.updates.map((u, k) => {
      if (u.clientID === mine && confirmed.length < unconfirmed.length) {
        confirmed.push([msg.version + k + 1, unconfirmed[confirmed.length].origin.annotation(Transaction.time)]);
      }
      return { changes: ChangeSet.fromJSON(u.changes), clientID: u.clientID };
    });
    this.inFlight = Math.max(0, this.inFlight - confirmed.length);
    return { transaction: receiveUpdates(state, updates), confirmed };
  }

  // the server refused the push: as behind, it is sent again once rebased; for good, nothing more is
  // sent (the reset that follows starts a new stream)
  refused(reason) {
    if (reason === "behind") this.inFlight = 0;
    else this.stopped = true;
  }

  // whether every local edit has been confirmed: the page's text is the server's at the synced version
  static inStep(state) { return sendableUpdates(state).length === 0; }
}

// a state at the server's text and version, keeping the undo history when asked (`historyField` of
// @codemirror/commands): the replacement of the text is then one undoable step
export function resetState(state, text, version, { extensions, historyField = null, keepHistory = true }) {
  let s = state;
  if (s.doc.toString() !== text) {
    s = s.update({ changes: { from: 0, to: s.doc.length, insert: text }, annotations: Transaction.userEvent.of("reset") }).state;
  }
  if (!keepHistory || !historyField) return EditorState.create({ doc: text, selection: clamp(s.selection, text.length), extensions: extensions(version) });
  const json = s.toJSON({ history: historyField });
  return EditorState.fromJSON(json, { extensions: extensions(version) }, { history: historyField });
}

function clamp(selection, length) {
  const r = selection.main;
  return { anchor: Math.min(r.anchor, length), head: Math.min(r.head, length) };
}
