// The number slider: a number of the script under the cursor (or alt-dragged) becomes a valuator. Moving
// the slider sends its values to the server, which sets them in the scene description and updates the
// scene; releasing it writes the value into the script's text.
import { formatNumber } from "./editor.js";

export class NumberSlider {
  constructor({ box, range, value, label }, { drag, release }) {
    this.el = { box, range, value, label };
    this.handlers = { drag, release };
    this.number = null;
    range.addEventListener("input", () => this.moved(Number(range.value)));
    range.addEventListener("change", () => this.released());
  }

  // attach to a number of the editor ({from, to, text, value, decimals}) or detach (null)
  attach(number) {
    if (this.active) return;   // not while dragging
    if (number && this.number && number.from === this.number.from && number.text === this.number.text) return;
    this.number = number;
    this.el.box.hidden = !number;
    if (!number) return;
    const v = number.value;
    this.decimals = Math.max(number.decimals, Math.abs(v) < 10 ? 2 : Math.abs(v) < 100 ? 1 : 0);
    const reach = Math.max(Math.abs(v), 1) * 2;
    const step = Math.pow(10, -this.decimals);
    this.el.range.min = String(v - reach); this.el.range.max = String(v + reach); this.el.range.step = String(step);
    this.el.range.value = String(v);
    this.el.value.textContent = number.text;
    this.el.label.textContent = `line ${number.line}: ${number.text}`;
  }

  literal(v) {
    const s = formatNumber(v, this.decimals);
    return s.startsWith("-") && this.number.wrapNegative ? `(${s})` : s;
  }

  moved(v) {
    if (!this.number) return;
    this.active = true;
    this.current = v;
    const text = this.literal(v);
    this.el.value.textContent = text;
    this.handlers.drag(this.number, v, text);
  }

  // alt-drag in the editor: dx pixels from where it started
  dragBy(number, phase, dx) {
    if (phase === "start") { this.active = false; this.attach(number); this.active = true; return; }
    const step = Math.pow(10, -this.decimals);
    const v = Number((number.value + Math.round(dx / 3) * step).toFixed(this.decimals));
    this.el.range.value = String(v);
    if (phase === "move") this.moved(v);
    else { this.current = v; this.released(); }
  }

  released() {
    if (!this.number || !this.active) { this.active = false; return; }
    this.active = false;
    const number = this.number, text = this.literal(this.current ?? number.value);
    this.number = null;
    this.handlers.release(number, text);
  }
}
