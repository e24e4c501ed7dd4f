// Charli in Jupyter: the anywidget front end of charli.notebook.Viewer. The studio's viewport and
// timeline (viewport.js, timeline.js) fed by the studio's scene packets (socket.js decodes them), which
// the kernel side sends as custom messages with one binary buffer: the same feed, over the widget's comm.
import { Viewport } from "./viewport.js";
import { Timeline } from "./timeline.js";
import { decodePacket } from "./socket.js";

function element(tag, attrs = {}, text = "") {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  if (text) el.textContent = text;
  return el;
}

function render({ model, el }) {
  el.classList.add("charli-widget");
  const stage = element("div", { class: "charli-stage" });
  stage.style.height = `${model.get("height")}px`;
  const bar = element("div", { class: "charli-timeline" });
  const play = element("button", { type: "button", title: "Play" }, "▶");
  const scrub = element("input", { type: "range", min: "0", max: "0", value: "0", step: "1", "aria-label": "Frame" });
  const number = element("input", { type: "number", value: "0", step: "1", "aria-label": "Frame number" });
  const label = element("span", { class: "charli-muted" });
  const every = element("input", { type: "checkbox" });
  const everyLabel = element("label", { title: "Play every frame as fast as it can be drawn" });
  everyLabel.append(every, " every frame");
  const error = element("div", { class: "charli-error" });
  bar.append(play, scrub, number, label, everyLabel);
  el.append(stage, bar, error);

  const viewport = new Viewport(stage, {});
  const timeline = new Timeline({ play, slider: scrub, number, label, everyFrame: every },
    (frame) => model.send({ type: "frame", frame }));
  const range = () => timeline.setRange({ first: model.get("first"), last: model.get("last"), fps: model.get("fps") });
  const showError = () => { error.textContent = model.get("error"); error.hidden = !model.get("error"); };
  range();
  showError();
  model.on("change:first", range);
  model.on("change:last", range);
  model.on("change:fps", range);
  model.on("change:error", showError);

  let drawn = 0;
  viewport.onFrameDrawn = () => {
    drawn += 1;
    el.dataset.drawn = String(drawn);
    timeline.drawn();
  };
  const onMessage = (msg, buffers) => {
    if (msg.type === "packet" && buffers && buffers.length) {
      const b = buffers[0];
      const bytes = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
      viewport.apply(decodePacket(bytes), b.byteLength);
      el.dataset.instances = String(viewport.instances.size);
      if (msg.answer) timeline.arrived(msg.frame);
    } else if (msg.type === "framing") {
      if (!(viewport.useSceneCamera && viewport.sceneCamera)) viewport.setFraming(msg.framing);
    }
  };
  model.on("msg:custom", onMessage);
  model.send({ type: "ready", aspect: viewport.aspect });
  return () => {
    model.off("msg:custom", onMessage);
    viewport.renderer.dispose();
  };
}

export default { render };
