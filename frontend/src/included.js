// An included file beside the script: its text read-only, on the definition the outline's click named.
// In: the server's "included" answer ({file, name, text, editable}) and the span to show. Out: a panel
// over the editor's lower part; "Open" (an editable script beside this one, with --allow-dir) asks the
// server to edit it instead, "Close" hides it.
import { EditorState } from "@codemirror/state";
import { EditorView, drawSelection, lineNumbers } from "@codemirror/view";
import { charliHighlighting, charliLanguage } from "./charli-mode.js";

export class IncludedView {
  // box: the panel (with .included-name, .included-open, .included-close and .included-text inside);
  // onOpen(name): open the file for editing
  constructor(box, onOpen) {
    this.box = box;
    this.file = null;
    this.name = null;
    this.view = null;
    this.names = {};
    box.querySelector(".included-close").addEventListener("click", () => this.hide());
    this.openButton = box.querySelector(".included-open");
    this.openButton.addEventListener("click", () => { if (this.name) onOpen(this.name); });
  }

  show(msg, from, to) {
    this.file = msg.file;
    this.name = msg.name;
    this.box.querySelector(".included-name").textContent = `${msg.name} (included${msg.editable ? "" : ", read-only"})`;
    this.box.querySelector(".included-name").title = msg.file;
    this.openButton.hidden = !msg.editable;
    const len = msg.text.length;
    const a = Math.min(Math.max(from ?? 0, 0), len), b = Math.min(Math.max(to ?? a, a), len);
    const state = EditorState.create({
      doc: msg.text,
      selection: { anchor: a, head: b },
      extensions: [lineNumbers(), drawSelection(), EditorState.readOnly.of(true), EditorView.editable.of(false),
        charliLanguage(this.names), charliHighlighting,
        EditorView.cspNonce.of(document.querySelector('meta[name="style-nonce"]')?.content || "")],
    });
    if (this.view) this.view.setState(state);
    else this.view = new EditorView({ parent: this.box.querySelector(".included-text"), state });
    this.box.hidden = false;
    this.view.dispatch({ effects: EditorView.scrollIntoView(a, { y: "start", yMargin: 20 }) });
  }

  get text() { return this.view && !this.box.hidden ? this.view.state.doc.toString() : null; }

  get selected() {
    if (!this.view || this.box.hidden) return null;
    const s = this.view.state.selection.main;
    return this.view.state.sliceDoc(s.from, s.to);
  }

  hide() { this.box.hidden = true; this.file = this.name = null; }
}
