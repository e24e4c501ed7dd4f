// Posing in the viewport: a move, rotate or scale gizmo (three.js TransformControls) on the instance picked.
//
// The gizmo holds a stand-in placed at the instance's origin: for moves and rotations oriented as the
// frame the statement stands in (its axes are the statement's translate and rotate axes), for scales as
// the instance itself (a scale acts along its own axes). Dragging it asks the server, one request in
// flight, for the edit that gives the instance the world matrix the drag makes (charli/kernel/posing.py):
// the page applies that edit to its text as the user's own, so it shows in the editor as the drag goes
// and a whole drag is undone as one step. Orbiting stops while the gizmo is dragged.
import * as THREE from "three";
import { TransformControls } from "three/addons/controls/TransformControls.js";

export class Posing {
  // viewport: the Viewport; request(mode, matrix(16, column-major), phase) asks for a pose edit
  constructor(viewport, { request, changed }) {
    this.viewport = viewport;
    this.request = request;
    this.changed = changed || (() => {});
    this.mode = "translate";
    this.target = null;            // {from, to, index, frame, count, matrix: Matrix4 (the instance's world)}
    this.proxy = new THREE.Object3D();
    viewport.gizmo.add(this.proxy);
    this.controls = new TransformControls(viewport.camera, viewport.renderer.domElement);
    this.controls.setSpace("local");
    this.controls.setSize(0.9);
    viewport.gizmo.add(this.controls.getHelper());
    this.controls.addEventListener("dragging-changed", (ev) => {
      viewport.controls.enabled = !ev.value;
      if (ev.value) this.began(); else this.ended();
    });
    this.controls.addEventListener("objectChange", () => this.moved());
    this.controls.addEventListener("change", () => viewport.requestRender());
    viewport.onGizmo = () => this.controls.axis !== null && this.target !== null;
    this.controls.detach();
    this.dragging = false;
  }

  // the instance picked: {from, to, index, frame, count, matrix (16, column-major)}, or null
  select(hit) {
    this.target = hit ? { ...hit, matrix: new THREE.Matrix4().fromArray(hit.matrix) } : null;
    if (!hit) { this.controls.detach(); this.viewport.requestRender(); return; }
    this.place();
    this.controls.attach(this.proxy);
    this.viewport.requestRender();
  }

  setMode(mode) {
    this.mode = mode;
    this.controls.setMode(mode);
    if (this.target) this.place();
    this.viewport.requestRender();
  }

  // the stand-in at the instance's origin, oriented for the mode (see above)
  place() {
    const W = this.target.matrix, pos = new THREE.Vector3(), quat = new THREE.Quaternion(), scale = new THREE.Vector3();
    W.decompose(pos, quat, scale);
    if (this.mode !== "scale" && this.target.frameMatrix) {
      new THREE.Matrix4().fromArray(this.target.frameMatrix).decompose(new THREE.Vector3(), quat, new THREE.Vector3());
    }
    this.proxy.position.copy(pos);
    this.proxy.quaternion.copy(quat);
    this.proxy.scale.set(1, 1, 1);
    this.proxy.updateMatrixWorld(true);
    this.start = this.proxy.matrixWorld.clone();
    this.world0 = W.clone();
  }

  // a point on a handle of the gizmo, in world space, as TransformControls sizes it (tests and the bench
  // drag it as a user would): along an axis ("X", "Y", "Z") for moves and scales, on its ring for turns
  handlePoint(axis) {
    const camera = this.viewport.camera;
    const distance = this.proxy.position.distanceTo(camera.position);
    const factor = distance * Math.min(1.9 * Math.tan(Math.PI * camera.fov / 360) / camera.zoom, 7) * this.controls.size / 4;
    const k = "XYZ".indexOf(axis), local = new THREE.Vector3();
    if (this.mode === "rotate") { local.setComponent((k + 1) % 3, 0.354); local.setComponent((k + 2) % 3, 0.354); }
    else local.setComponent(k, 0.45);
    return this.proxy.localToWorld(local.multiplyScalar(factor)).toArray();
  }

  // the statement's span moved with an edit of the text (mapPos of CodeMirror changes)
  mapSpan(mapPos) {
    if (!this.target) return;
    this.target.from = mapPos(this.target.from, 1);
    this.target.to = mapPos(this.target.to, 1);
  }

  began() {
    this.dragging = true;
    this.phase = "start";
  }

  moved() {
    if (!this.target) return;
    this.proxy.updateMatrixWorld(true);
    // the instance follows the stand-in: W' = stand-in now · stand-in at the start⁻¹ · W at the start
    const W = this.proxy.matrixWorld.clone().multiply(this.start.clone().invert()).multiply(this.world0);
    this.wanted = W;
    this.request(this.mode, W.toArray(), this.phase);
    this.phase = "move";
  }

  ended() {
    this.dragging = false;
    if (this.wanted) this.request(this.mode, this.wanted.toArray(), "end");
    if (this.wanted && this.target) this.target.matrix.copy(this.wanted);
    this.wanted = null;
    this.place();
  }
}
