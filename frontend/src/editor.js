// The script editor: CodeMirror 6 with Charli highlighting, the server's diagnostics inline (after a pause
// in typing), numbers that become sliders (put the cursor on a number or select it; or alt-drag it
// sideways), optional line wrapping, and the edit stream of collab.js: the editor's text is the server's
// at the synced version plus this page's unconfirmed edits.
import { ChangeSet, Compartment, EditorState, Transaction } from "@codemirror/state";
import { EditorView, drawSelection, highlightActiveLine, highlightActiveLineGutter, keymap, lineNumbers } from "@codemirror/view";
import { defaultKeymap, history, historyField, historyKeymap, indentWithTab, isolateHistory } from "@codemirror/commands";
import { bracketMatching, indentOnInput, indentUnit, syntaxTree } from "@codemirror/language";
import { lintGutter, setDiagnostics } from "@codemirror/lint";
import { charliHighlighting, charliLanguage } from "./charli-mode.js";
import { Sync, collabAt, getSyncedVersion, resetState } from "./collab.js";

const NUMBER = /(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?/g;
const OPERAND_END = /[A-Za-z0-9_)\]>}.]/;
// diagnostics wait for this long a pause in typing (a line being typed is not an error yet)
export const DIAGNOSTICS_PAUSE = 800;

export function formatNumber(value, decimals) {
  let s = value.toFixed(Math.max(0, Math.min(decimals, 12)));
  if (s.includes(".")) s = s.replace(/0+$/, "").replace(/\.$/, "");
  if (s === "-0") s = "0";
  return s;
}

export class Editor {
  // handlers: onPush(msg), onSelection(from, to), onNumber(number | null), onAltDrag(number, phase, value),
  // onLocal() (the page's text changed by the user), onChanges(changeSet) (any change of the text),
  // onConfirmed([[version, time], ...]) (edits of this page the server took)
  constructor(parent, handlers) {
    this.handlers = handlers;
    this.sync = new Sync();
    this.clientID = "";
    this.names = {};
    this.language = new Compartment();
    this.wrapping = new Compartment();
    this.wrap = false;
    this.lastTyped = -Infinity;
    this.diagnosticsTimer = null;
    this.view = new EditorView({ parent, state: EditorState.create({ doc: "", extensions: this.extensions(0) }) });
  }

  extensions(version) {
    return [
      lineNumbers(), highlightActiveLineGutter(), highlightActiveLine(), history(), drawSelection(),
      indentOnInput(), bracketMatching(), indentUnit.of("    "), lintGutter(),
      this.language.of(charliLanguage(this.names)), charliHighlighting,
      this.wrapping.of(this.wrap ? EditorView.lineWrapping : []),
      keymap.of([indentWithTab, ...defaultKeymap, ...historyKeymap]),   // Ctrl-S: main.js, for the whole page
      EditorView.cspNonce.of(document.querySelector('meta[name="style-nonce"]')?.content || ""),
      EditorView.updateListener.of((u) => this.updated(u)),
      EditorView.domEventHandlers({ mousedown: (ev, view) => this.altDrag(ev, view) }),
      collabAt(version, this.clientID),
    ];
  }

  setNames(names) {
    this.names = names;
    this.view.dispatch({ effects: this.language.reconfigure(charliLanguage(names)) });
  }

  setWrap(on) {
    this.wrap = on;
    this.view.dispatch({ effects: this.wrapping.reconfigure(on ? EditorView.lineWrapping : []) });
  }

  get text() { return this.view.state.doc.toString(); }
  // the version of the server's text this page last received, and whether its text is that text
  get version() { return getSyncedVersion(this.view.state); }
  get inStep() { return Sync.inStep(this.view.state); }

  // ---------------------------------------------------------------- the edit stream
  // the text the page opens with: not an edit, so there is nothing to undo
  start(text, version, clientID) {
    this.clientID = clientID;
    this.sync = new Sync();
    this.view.setState(EditorState.create({ doc: text, extensions: this.extensions(version) }));
  }

  // the server's text replaces the page's (a reload, or an edit it could not take): with `keepHistory`
  // one undoable step, so Ctrl-Z brings the page's text back
  reset(text, version, keepHistory) {
    const sel = this.view.state.selection.main;
    this.sync = new Sync();
    this.view.setState(resetState(this.view.state, text, version,
      { extensions: (v) => this.extensions(v), historyField, keepHistory }));
    this.select(sel.from, sel.to, false);
  }

  receive(msg) {
    const { transaction, confirmed } = this.sync.receive(this.view.state, msg);
    if (transaction) this.view.dispatch(transaction);
    if (confirmed.length) this.handlers.onConfirmed?.(confirmed);
    this.send();
  }

  refused(reason) { this.sync.refused(reason); this.send(); }

  send() {
    const msg = this.sync.push(this.view.state);
    if (msg) this.handlers.onPush(msg);
  }

  updated(u) {
    const local = u.transactions.some((tr) => tr.docChanged && !tr.annotation(Transaction.remote));
    if (local) {
      this.lastTyped = performance.now();
      this.handlers.onLocal?.();
    }
    if (u.docChanged) {
      this.handlers.onChanges?.(u.changes);
      this.send();
    }
    if (u.selectionSet || local) {   // the user's cursor
      const sel = u.state.selection.main;
      this.handlers.onSelection(sel.from, sel.to);
      this.handlers.onNumber(this.dragging ? this.dragging.number : this.numberAround(sel.from, sel.to));
    }
  }

  // changes the server proposed (a pose, a cue moved) for the text at `version`: applied as the user's own
  // edit (undoable), if the page is still at that text; `isolate`: start a new undo step ("before"),
  // or close it ("after")
  propose(changesJSON, version, { userEvent = "input", isolate = null } = {}) {
    if (version !== this.version || !this.inStep) return false;
    const changes = ChangeSet.fromJSON(changesJSON);
    if (changes.length !== this.view.state.doc.length) return false;
    if (changes.empty && !isolate) return true;
    const annotations = [Transaction.userEvent.of(userEvent)];
    if (isolate) annotations.push(isolateHistory.of(isolate));
    this.view.dispatch({ changes, annotations });
    return true;
  }

  // ---------------------------------------------------------------- diagnostics
  // show the server's diagnostics now when they clear errors, else after a pause in typing
  diagnose(items) {
    clearTimeout(this.diagnosticsTimer);
    const wait = DIAGNOSTICS_PAUSE - (performance.now() - this.lastTyped);
    if (!items.length || wait <= 0) { this.showDiagnostics(items); return; }
    const version = this.version;
    this.diagnosticsTimer = setTimeout(() => { if (version === this.version && this.inStep) this.diagnose(items); }, wait);
  }

  showDiagnostics(items) {
    const len = this.view.state.doc.length;
    const diags = items.map((d) => ({ from: Math.min(d.from, len), to: Math.min(Math.max(d.to, d.from), len),
      severity: d.severity || "error", message: d.line ? `${d.line}:${d.column}: ${d.message}` : d.message, source: "charli" }));
    this.view.dispatch(setDiagnostics(this.view.state, diags));
    this.shownDiagnostics = items;
  }

  select(from, to, scroll = true) {
    const len = this.view.state.doc.length;
    this.view.dispatch({ selection: { anchor: Math.min(from, len), head: Math.min(to, len) }, scrollIntoView: scroll });
  }

  replace(from, to, text) {
    this.view.dispatch({ changes: { from, to, insert: text }, selection: { anchor: from, head: from + text.length },
      annotations: Transaction.userEvent.of("input.slider") });
  }

  focus() { this.view.focus(); }

  // ---------------------------------------------------------------- numbers
  // the number token at [from, to] (a selection inside it, or the cursor on it): {from, to, text, value, decimals}
  numberAround(from, to) {
    const state = this.view.state;
    const line = state.doc.lineAt(from);
    if (to > line.to) return null;
    const text = line.text;
    NUMBER.lastIndex = 0;
    let m;
    while ((m = NUMBER.exec(text)) !== null) {
      let a = line.from + m.index, b = a + m[0].length;
      const before = text[m.index - 1];
      if (before && /[A-Za-z_0-9.]/.test(before)) continue;   // part of a name
      if (from < a - 1 || to > b || (from < a && !(from === a - 1 && before === "-"))) continue;
      const node = syntaxTree(state).resolveInner(a + 1, -1);
      if (node.name !== "number") continue;
      // a minus sign belongs to the number when it is unary (after an operator, a bracket or a comma)
      if (before === "-") {
        let k = m.index - 2;
        while (k >= 0 && text[k] === " ") k--;
        if (k < 0 || !OPERAND_END.test(text[k])) a -= 1;
      }
      const literal = state.doc.sliceString(a, b);
      const decimals = (m[1].split(".")[1] || "").length;
      return { from: a, to: b, text: literal, value: Number(literal), decimals, line: line.number, ...this.context(a, b) };
    }
    return null;
  }

  context(a, b) {
    // whether a negative value written here needs parentheses (after an operator, or before `^`)
    const doc = this.view.state.doc;
    const before = doc.sliceString(Math.max(0, a - 8), a).trimEnd();
    const after = doc.sliceString(b, Math.min(doc.length, b + 8)).trimStart();
    return { wrapNegative: /[-+*/%^]$/.test(before) || after.startsWith("^") };
  }

  altDrag(ev, view) {
    if (!ev.altKey || ev.button !== 0) return false;
    const pos = view.posAtCoords({ x: ev.clientX, y: ev.clientY });
    if (pos == null) return false;
    const number = this.numberAround(pos, pos);
    if (!number) return false;
    ev.preventDefault();
    this.dragging = { number, x0: ev.clientX };
    this.handlers.onAltDrag(number, "start", number.value);
    const move = (e) => this.handlers.onAltDrag(number, "move", e.clientX - this.dragging.x0);
    const up = (e) => {
      window.removeEventListener("pointermove", move);
      window.removeEventListener("pointerup", up);
      const dx = e.clientX - this.dragging.x0;
      this.dragging = null;
      this.handlers.onAltDrag(number, "end", dx);
    };
    window.addEventListener("pointermove", move);
    window.addEventListener("pointerup", up);
    return true;
  }
}
