// The script editor: CodeMirror 6 with Charli highlighting, the server's diagnostics inline, and numbers
// that become sliders (put the cursor on a number or select it; or alt-drag it sideways).
import { Annotation, Compartment, EditorState } from "@codemirror/state";
import { EditorView, drawSelection, highlightActiveLine, highlightActiveLineGutter, keymap, lineNumbers } from "@codemirror/view";
import { defaultKeymap, history, historyKeymap, indentWithTab } from "@codemirror/commands";
import { bracketMatching, indentOnInput, indentUnit, syntaxTree } from "@codemirror/language";
import { lintGutter, setDiagnostics } from "@codemirror/lint";
import { charliHighlighting, charliLanguage } from "./charli-mode.js";

// a transaction that brings in the server's text (a reload, another page's edit): not sent back
export const remote = Annotation.define();
const NUMBER = /(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?/g;
const OPERAND_END = /[A-Za-z0-9_)\]>}.]/;

export function formatNumber(value, decimals) {
  let s = value.toFixed(Math.max(0, Math.min(decimals, 12)));
  if (s.includes(".")) s = s.replace(/0+$/, "").replace(/\.$/, "");
  if (s === "-0") s = "0";
  return s;
}

export class Editor {
  // handlers: onEdit(changesJSON, newLength, baseVersion), onSelection(from, to), onNumber(number | null),
  // onAltDrag(number, phase, value)
  constructor(parent, handlers) {
    this.handlers = handlers;
    this.version = 0;
    this.language = new Compartment();
    this.view = new EditorView({
      parent,
      state: EditorState.create({
        doc: "",
        extensions: [
          lineNumbers(), highlightActiveLineGutter(), highlightActiveLine(), history(), drawSelection(),
          indentOnInput(), bracketMatching(), indentUnit.of("    "), lintGutter(),
          this.language.of(charliLanguage()), charliHighlighting,
          keymap.of([indentWithTab, ...defaultKeymap, ...historyKeymap]),   // Ctrl-S: main.js, for the whole page
          EditorView.cspNonce.of(document.querySelector('meta[name="style-nonce"]')?.content || ""),
          EditorView.updateListener.of((u) => this.updated(u)),
          EditorView.domEventHandlers({ mousedown: (ev, view) => this.altDrag(ev, view) }),
        ],
      }),
    });
  }

  setNames(names) {
    this.view.dispatch({ effects: this.language.reconfigure(charliLanguage(names)) });
  }

  get text() { return this.view.state.doc.toString(); }

  // the server's text: replaces the document (undoable, so nothing typed is lost), not sent back
  setText(text, version) {
    const doc = this.view.state.doc;
    if (doc.toString() !== text) {
      this.view.dispatch({ changes: { from: 0, to: doc.length, insert: text }, annotations: remote.of(true) });
    }
    this.version = version;
  }

  updated(u) {
    const remoteChange = u.transactions.some((tr) => tr.annotation(remote));
    if (u.docChanged && !remoteChange) {
      const base = this.version;
      this.version += 1;
      this.handlers.onEdit(u.changes.toJSON(), u.state.doc.length, base);
    }
    if ((u.selectionSet || u.docChanged) && !remoteChange) {   // the user's cursor, not a reload's
      const sel = u.state.selection.main;
      this.handlers.onSelection(sel.from, sel.to);
      this.handlers.onNumber(this.dragging ? this.dragging.number : this.numberAround(sel.from, sel.to));
    }
  }

  showDiagnostics(items) {
    const len = this.view.state.doc.length;
    const diags = items.map((d) => ({ from: Math.min(d.from, len), to: Math.min(Math.max(d.to, d.from), len),
      severity: d.severity || "error", message: d.line ? `${d.line}:${d.column}: ${d.message}` : d.message, source: "charli" }));
    this.view.dispatch(setDiagnostics(this.view.state, diags));
  }

  select(from, to) {
    const len = this.view.state.doc.length;
    this.view.dispatch({ selection: { anchor: Math.min(from, len), head: Math.min(to, len) }, scrollIntoView: true });
  }

  replace(from, to, text) {
    this.view.dispatch({ changes: { from, to, insert: text }, selection: { anchor: from, head: from + text.length } });
  }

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
