// The 3D viewport: three.js, fed by the server's scene packets (charli/studio/mirror.py).
//
// Instances are drawn in batches (batches.js), Lambert-shaded with flat normals under the light rig of
// lights.js, in two layers (layers.js): what stands still, drawn once, and what moves; highlighted
// instances are outlined over them (highlight.js), and the posing gizmo drawn last. A packet adds and
// removes instances and rewrites the matrices and colours of those that changed, and the picture is
// drawn again: the work per frame follows what changed, not the size of the scene.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { FILL, LINE, Shape, WIRE, determinant, makeBatch } from "./batches.js";
import { Damage } from "./damage.js";
import { Labels, Outline } from "./highlight.js";
import { Layers } from "./layers.js";
import { Rig } from "./lights.js";

export const BACKGROUND = 0xf2f4f7;
const DAMAGE_LIMIT = 5000;   // moving instances past which a frame is drawn whole rather than by tiles

// IEC 61966-2-1, as charli.colour.srgb_to_linear
export function srgbToLinear(c) { return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4); }

// ------------------------------------------------------------------ the viewport
export class Viewport {
  constructor(container, { onPick } = {}) {
    // the colour convention of the gl renderer (DESIGN.md §8): the script's colours are sRGB, converted
    // to linear light (colourOf) and shaded there; the picture is written as sRGB
    THREE.ColorManagement.enabled = true;
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.shadowMap.enabled = true;                 // the key's soft shadows (lights.js)
    this.renderer.shadowMap.type = THREE.PCFSoftShadowMap;
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.outline = new Outline();
    this.gizmo = new THREE.Scene();   // the posing gizmo (pose.js), drawn over everything
    this.layers = new Layers(this.renderer, BACKGROUND, [this.outline.scene, this.gizmo]);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
    this.camera.position.set(4, 3, 6);
    this.rig = new Rig([this.layers.still, this.layers.moving]);
    this.auto = true;              // the camera is the automatic framing (the user has not moved it since)
    this.confined = true;          // the moving layer's ground drawn only where what moves casts (false: whole)
    this.tiled = true;             // a frame drawn again only where what moves can change it (false: whole)
    this.makeControls();
    this.shapes = new Map();       // geometry id -> Shape
    this.instances = new Map();    // instance id -> {gid, look, batch, moving}
    this.batches = new Map();      // key -> Batch
    this.labels = new Labels();
    this.highlighted = new Set();
    this.highlightedStatements = [];
    this.sceneCamera = null;
    this.useSceneCamera = true;
    this.onPick = onPick;
    this.frame = 0;
    this.stats = { packets: 0, bytes: 0, renders: 0, framings: 0, framingAnswers: 0, frameRenders: 0, lastBytes: 0, renderTimes: [], log: [] };
    this.pendingRender = false;
    this.newFrame = false;
    this.raycaster = new THREE.Raycaster();
    this.listenForClicks();
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = "100%";
    this.renderer.domElement.style.height = "100%";
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  get aspect() { return this.camera.aspect; }

  // orbit controls around the camera's up as it is now: they read `camera.up` when made, so a framing
  // that changes it (a top-down view) makes them again
  makeControls() {
    const target = this.controls ? this.controls.target.clone() : new THREE.Vector3();
    const enabled = this.controls ? this.controls.enabled : true;
    this.controls?.dispose();
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.copy(target);
    this.controls.enabled = enabled;
    // the user moving the camera leaves the scene's camera and the automatic framing (a click does not)
    this.controls.addEventListener("start", () => { this.orbiting = true; });
    this.controls.addEventListener("end", () => { this.orbiting = false; });
    this.controls.addEventListener("change", () => {
      if (this.orbiting) {
        this.auto = false;
        this.onUserMove?.();
        if (this.useSceneCamera) { this.useSceneCamera = false; this.onCameraMode?.(false); }
      }
      this.requestRender();
    });
    this.controls.update();
  }

  // ---------------------------------------------------------------- packets
  apply({ header, sections }, bytes = 0) {
    if (header.type === "scene") this.clear();
    const S = sections;
    // 1. new geometries
    let v = 0, x = 0, z = 0;
    for (const g of header.geometries) {
      this.shapes.get(g.id)?.dispose();
      this.shapes.set(g.id, new Shape(g.role, S["geometry.vertices"].subarray(v, v + g.vertices),
        S["geometry.index"].subarray(x, x + g.index), S["geometry.sizes"].subarray(z, z + g.sizes), g.orientation));
      v += g.vertices; x += g.index; z += g.sizes;
    }
    // 2. contexts, 3. instances removed, 4. added, with their statements
    if (header.contexts) {
      const ids = S["contexts.id"], parents = S["contexts.parent"], sids = S["contexts.statement"];
      for (let k = 0; k < ids.length; k++) this.labels.context(ids[k], parents[k], sids[k]);
    }
    if (header.removed) for (const id of S["removed.id"]) this.removeInstance(id, true);
    if (header.added) {
      const ids = S["added.id"], gids = S["added.geometry"], looks = S["added.look"], ms = S["added.matrix"];
      const sids = S["added.statement"], cids = S["added.context"];
      for (let k = 0; k < ids.length; k++) {
        this.addInstance(ids[k], gids[k], looks.subarray(k * 5, k * 5 + 5), ms.subarray(k * 16, k * 16 + 16));
        this.labels.set(ids[k], sids[k], cids[k]);
      }
    }
    if (header.relabelled) {
      const ids = S["relabelled.id"], sids = S["relabelled.statement"], cids = S["relabelled.context"];
      for (let k = 0; k < ids.length; k++) this.labels.set(ids[k], sids[k], cids[k]);
    }
    // 4. new geometry for some, 5. new looks, 6. new matrices
    if (header.reshaped) {
      const ids = S["reshaped.id"], gids = S["reshaped.geometry"];
      for (let k = 0; k < ids.length; k++) {
        const inst = this.instances.get(ids[k]);
        const m = inst.batch.matrixOf(ids[k]);
        this.removeInstance(ids[k]);
        this.addInstance(ids[k], gids[k], inst.look, m, inst.moving);
      }
    }
    if (header.looks) {
      const ids = S["looks.id"], looks = S["looks.look"];
      for (let k = 0; k < ids.length; k++) {
        const inst = this.instances.get(ids[k]);
        const look = looks.slice(k * 5, k * 5 + 5);
        const m = inst.batch.matrixOf(ids[k]);
        if (this.batchKey(inst.gid, look, m, true) !== inst.batch.key) {
          this.removeInstance(ids[k]);
          this.addInstance(ids[k], inst.gid, look, m, true);
        } else {
          inst.look = look;
          inst.batch.setColour(ids[k], this.colourOf(ids[k], look));
        }
      }
    }
    if (header.moved) {
      const ids = S["moved.id"], ms = S["moved.matrix"];
      for (let k = 0; k < ids.length; k++) {
        const inst = this.instances.get(ids[k]), m = ms.subarray(k * 16, k * 16 + 16);
        if (this.batchKey(inst.gid, inst.look, m, true) === inst.batch.key) inst.batch.setMatrix(ids[k], m);
        else { this.removeInstance(ids[k]); this.addInstance(ids[k], inst.gid, inst.look, m, true); }   // starts moving, or now mirrored
        this.outline.move(ids[k], m);
      }
    }
    if (header.added || header.removed || header.relabelled || header.reshaped) this.highlightStatements(this.highlightedStatements);
    // 7. geometries no instance uses any more
    for (const gid of header.drop) { this.shapes.get(gid)?.dispose(); this.shapes.delete(gid); }
    if ("camera" in header) { this.sceneCamera = header.camera; if (this.useSceneCamera) this.applySceneCamera(); }
    if (this.framed === "pending") this.framed = this.bounds() || "pending";
    this.frame = header.frame;
    this.version = header.version;
    this.changed = true;
    this.stats.packets += 1; this.stats.bytes += bytes; this.stats.lastBytes = bytes;
    const log = this.stats.log;   // what the last packets carried (for the bench)
    log.push({ frame: header.frame, bytes, added: header.added, removed: header.removed, moved: header.moved,
      looks: header.looks, reshaped: header.reshaped, geometries: header.geometries.length, at: performance.now() });
    if (log.length > 2000) log.splice(0, 1000);
    this.newFrame = true;
    // a packet that changes nothing (a frame where nothing moves, a number dragged that nothing shows)
    // needs no drawing: the picture shown is already its picture (software WebGL draws a still scene of
    // 10,000 cubes in a good part of a second)
    const empty = !header.geometries.length && !header.drop.length && !header.added && !header.removed &&
      !header.moved && !header.looks && !header.reshaped && !("camera" in header);
    this.requestRender(!empty);
  }

  // the batch an instance belongs to: its geometry, how it is drawn, its opacity, and the side of the
  // faces that show (a closed surface's outside; its inside when the instance's matrix mirrors it)
  // (and the layer: moving, or still; transparent instances are drawn last, so always with the moving)
  batchKey(gid, look, matrix, moving) {
    const kind = look[4], op = Math.round(look[3] * 64) / 64;
    const orientation = kind === FILL ? this.shapes.get(gid).orientation : 0;
    const side = orientation === 0 ? THREE.DoubleSide : orientation * determinant(matrix) > 0 ? THREE.FrontSide : THREE.BackSide;
    return `${gid}:${kind}:${op}:${side}:${moving || op < 1 ? 1 : 0}`;
  }

  // an instance's colour in linear light (the look's is sRGB, as the script wrote it)
  colourOf(id, look) { return [srgbToLinear(look[0]), srgbToLinear(look[1]), srgbToLinear(look[2])]; }

  addInstance(id, gid, look, matrix, moving = false) {
    look = Float32Array.from(look);
    const key = this.batchKey(gid, look, matrix, moving);
    const parts = key.split(":");
    const layer = parts[4] === "1";
    let batch = this.batches.get(key);
    if (!batch) {
      const kind = look[4] === LINE ? LINE : look[4] === WIRE ? WIRE : FILL;
      batch = makeBatch(this.layers.scene(layer), this.shapes.get(gid), kind, Math.round(look[3] * 64) / 64, Number(parts[3]));
      batch.key = key;
      batch.moving = layer;
      this.batches.set(key, batch);
    }
    batch.add(id, matrix, this.colourOf(id, look));
    if (!layer) this.layers.stillDirty = true;
    this.instances.set(id, { gid, look, batch, moving: layer });
    if (this.outline.has(id)) { this.outline.remove(id); this.outline.add(id, gid, this.shapes.get(gid), matrix); }
  }

  // take an instance out of its batch; `gone`: the server removed it (else it moves to another batch)
  removeInstance(id, gone = false) {
    const inst = this.instances.get(id);
    if (!inst) return;
    inst.batch.remove(id);
    if (!inst.batch.moving) this.layers.stillDirty = true;
    if (inst.batch.empty) { inst.batch.dispose(); this.batches.delete(inst.batch.key); }
    this.instances.delete(id);
    if (gone) {
      this.labels.delete(id);
      if (this.outline.has(id)) { this.outline.remove(id); this.highlighted.delete(id); }
    }
  }

  clear() {
    for (const b of this.batches.values()) b.dispose();
    for (const s of this.shapes.values()) s.dispose();
    this.batches.clear(); this.shapes.clear(); this.instances.clear(); this.highlighted.clear();
    this.labels.clear(); this.outline.clear();
  }

  // ---------------------------------------------------------------- highlighting
  // outline the instances that statements made (the server names statements; labels find instances)
  highlightStatements(statements) {
    this.highlightedStatements = statements;
    this.highlight(this.labels.instancesOf(statements));
  }

  highlight(ids) {
    const before = this.highlighted;
    this.highlighted = new Set(ids);
    for (const id of before) if (!this.highlighted.has(id)) this.outline.remove(id);
    for (const id of this.highlighted) {
      if (before.has(id) && this.outline.has(id)) continue;
      const inst = this.instances.get(id);
      if (inst) this.outline.add(id, inst.gid, this.shapes.get(inst.gid), inst.batch.matrixOf(id));
    }
    this.requestRender();
  }

  // ---------------------------------------------------------------- camera
  setFraming({ eye, target, up, fov, box }) {
    this.camera.up.set(...up);
    this.camera.position.set(...eye);
    this.camera.fov = fov;
    this.camera.updateProjectionMatrix();
    this.controls.target.set(...target);
    this.makeControls();
    this.auto = true;
    // what the framing was made for: the server's box over the animation (grown by what is drawn), or
    // what is drawn (known with the next packet)
    const drawn = this.bounds();
    const over = box ? new THREE.Box3(new THREE.Vector3(...box[0]), new THREE.Vector3(...box[1])) : null;
    this.framed = over ? (drawn ? over.union(drawn) : over) : (drawn || "pending");
    this.requestRender();
  }

  // the box the shadows and the ground are fitted to: the one the framing was made for (the scene's box
  // over the animation when the server frames it so, look.animation_camera) grown by what is drawn now,
  // so that they keep still while the animation plays
  shadowBox() {
    const box = this.bounds();
    if (this.framed instanceof THREE.Box3) return box ? box.union(this.framed) : this.framed.clone();
    return box;
  }

  // where the moving layer can change the picture (damage.js): each moving instance's box and the ground
  // its shadow can reach; null for anywhere (the outlines or the gizmo changed or are shown, or so many
  // instances move that marking them would cost more than it saves)
  damage() {
    const outlined = this.outline.changed;
    this.outline.changed = false;
    if (!this.tiled || outlined || this.gizmo.children.some((o) => o.visible && o.children.length)) return null;
    const size = this.renderer.getDrawingBufferSize(new THREE.Vector2()), d = new Damage(size.x, size.y);
    const vp = new THREE.Matrix4().multiplyMatrices(this.camera.projectionMatrix, this.camera.matrixWorldInverse);
    const y = this.rig.groundY(1);
    let n = 0;
    for (const b of this.batches.values()) {
      if (!b.moving) continue;
      if ((n += b.ids.length) > DAMAGE_LIMIT) return null;
      b.eachBox((box) => {
        d.box(vp, box);
        if (b.kind !== FILL) return;
        const reach = this.rig.reach(1, box);
        if (reach === null) d.all();
        else if (reach !== "none") d.ground(vp, reach, y);
      });
      if (d.whole) break;
    }
    return d;
  }

  // the world box of what casts shadows in the moving layer (its filled instances), perhaps empty
  movingCasters() {
    const box = new THREE.Box3();
    for (const b of this.batches.values()) if (b.moving && b.kind === FILL) b.expand(box);
    return box;
  }

  // the world box of everything drawn ([min, max]), or null for an empty scene
  bounds() {
    const box = new THREE.Box3();
    for (const b of this.batches.values()) b.expand(box);
    return box.isEmpty() ? null : box;
  }

  // whether the scene grew out of what the last framing was made for, so that some of it is out of the
  // picture (its points projected outside it)
  cutOff() {
    const box = this.bounds();
    if (!box || !(this.framed instanceof THREE.Box3)) return false;
    if (this.framed.clone().expandByScalar(1e-6 * (1 + this.framed.getSize(new THREE.Vector3()).length())).containsBox(box)) return false;
    this.camera.updateMatrixWorld();
    const m = new THREE.Matrix4().multiplyMatrices(this.camera.projectionMatrix, this.camera.matrixWorldInverse);
    for (const b of this.batches.values()) if (!b.inside(m)) return true;
    return false;
  }

  applySceneCamera() {
    const c = this.sceneCamera;
    if (!c) return;
    const m = new THREE.Matrix4().fromArray(c.matrix);
    const pos = new THREE.Vector3(), quat = new THREE.Quaternion(), scale = new THREE.Vector3();
    m.decompose(pos, quat, scale);
    const distance = Math.max(this.camera.position.distanceTo(this.controls.target), 1e-3);
    this.camera.position.copy(pos);
    this.camera.quaternion.copy(quat);
    this.camera.up.set(0, 1, 0).applyQuaternion(quat);
    this.camera.fov = c.fov;
    this.controls.target.copy(new THREE.Vector3(0, 0, -distance).applyQuaternion(quat).add(pos));
    this.camera.updateProjectionMatrix();
    this.makeControls();
    this.camera.quaternion.copy(quat);
    this.requestRender();
  }

  setSceneCamera(on) {
    this.useSceneCamera = on;
    if (on) this.applySceneCamera();
    else this.auto = false;   // the view left where the scene's camera was: the user's now
  }

  // ---------------------------------------------------------------- picking
  listenForClicks() {
    const el = this.renderer.domElement;
    let down = null;
    el.addEventListener("pointerdown", (ev) => {
      down = this.onGizmo?.() ? null : { x: ev.clientX, y: ev.clientY, t: performance.now() };
    });
    el.addEventListener("pointerup", (ev) => {
      if (!down || Math.hypot(ev.clientX - down.x, ev.clientY - down.y) > 4 || performance.now() - down.t > 600) return;
      down = null;
      const r = el.getBoundingClientRect();
      const ray = this.rayAt((ev.clientX - r.left) / r.width, (ev.clientY - r.top) / r.height);
      this.onPick?.(ray.origin, ray.direction);
    });
  }

  rayAt(u, v) {
    // (u, v) from the top left, 0 to 1: the ray in world space through that point of the picture
    this.raycaster.setFromCamera(new THREE.Vector2(u * 2 - 1, 1 - v * 2), this.camera);
    const { origin, direction } = this.raycaster.ray;
    return { origin: [origin.x, origin.y, origin.z], direction: [direction.x, direction.y, direction.z] };
  }

  // where a world point is seen, in CSS pixels from the canvas's top left (for tests and the bench)
  toPixel([x, y, z]) {
    const p = new THREE.Vector3(x, y, z).project(this.camera);
    const r = this.renderer.domElement.getBoundingClientRect();
    return { x: (p.x + 1) / 2 * r.width, y: (1 - p.y) / 2 * r.height, inFront: p.z < 1 };
  }

  // ---------------------------------------------------------------- drawing
  // a picture for the next animation frame (`draw` false: only the bookkeeping of a frame shown, when
  // nothing in the picture changed)
  requestRender(draw = true) {
    this.drawWanted ||= draw;
    if (this.pendingRender) return;
    this.pendingRender = true;
    requestAnimationFrame(() => {
      this.pendingRender = false;
      const drawNow = this.drawWanted;
      this.drawWanted = false;
      if (drawNow) this.render();
      else this.shown();
    });
  }

  render() {
    this.draw();
    this.shown();
  }

  draw() {
    const d = Math.max(this.camera.position.distanceTo(this.controls.target), 1e-4);
    this.camera.near = d / 1000; this.camera.far = d * 1000;
    this.camera.updateProjectionMatrix();
    for (const b of this.batches.values()) b.flush();
    this.outline.flush();
    this.camera.updateMatrixWorld();
    this.rig.fit(this.shadowBox());
    this.rig.follow(this.camera);
    const damage = this.damage();
    if (this.confined) this.rig.confine(1, this.movingCasters());   // the moving layer's ground: only under what moves
    this.layers.render(this.camera, damage);
    this.stats.renders += 1;
  }

  // a new frame is on the screen: say so (the timeline asks for the next; the page measures edits)
  shown() {
    if (this.newFrame) {
      this.newFrame = false;
      this.stats.frameRenders += 1;
      this.stats.renderTimes.push(performance.now());
      if (this.stats.renderTimes.length > 1000) this.stats.renderTimes.splice(0, 500);
      this.onFrameDrawn?.(this.frame);
    }
  }
}
