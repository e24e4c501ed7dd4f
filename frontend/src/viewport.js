// The 3D viewport: three.js, fed by the server's scene packets (charli/studio/mirror.py).
//
// Every instance of one geometry drawn the same way is one batch: an InstancedMesh for filled surfaces
// (Lambert shading, flat normals, the default light rig of the gl renderer), an instanced line set for
// wireframes and line primitives. A packet adds and removes instances, writes the matrices and colours
// of those that changed into the batches' instance buffers, and the picture is drawn again — the work
// per frame follows what changed, not the size of the scene.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

export const BACKGROUND = 0xf2f4f7;
const HIGHLIGHT = [1.0, 0.62, 0.1];
const FILL = 0, WIRE = 1, LINE = 2;
// the gl renderer's default rig (charli/render/lights.py), in camera coordinates; three's Lambert
// divides by pi, so intensities are scaled by it
const KEY_FROM = [-0.5, 0.6, 0.6], FILL_FROM = [0.9, 0.0, 0.45];
const KEY = 0.8, FILL_LIGHT = 0.25, AMBIENT = 0.2;

const LINE_VERTEX = `
attribute vec4 im0; attribute vec4 im1; attribute vec4 im2; attribute vec4 im3; attribute vec3 icolour;
varying vec3 vColour;
void main() {
  vColour = icolour;
  gl_Position = projectionMatrix * viewMatrix * (mat4(im0, im1, im2, im3) * vec4(position, 1.0));
}`;
const LINE_FRAGMENT = `
uniform float opacity;
varying vec3 vColour;
void main() { gl_FragColor = vec4(vColour, opacity); }`;

// ------------------------------------------------------------------ geometry
function surfaceGeometry(vertices, index, sizes) {
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(vertices, 3));
  let tris = index;
  if (sizes.length) {   // polygons: fans of triangles
    let n = 0;
    for (const s of sizes) n += Math.max(0, s - 2) * 3;
    tris = new Uint32Array(n);
    let at = 0, c = 0;
    for (const s of sizes) {
      for (let k = 1; k + 1 < s; k++) { tris[at++] = index[c]; tris[at++] = index[c + k]; tris[at++] = index[c + k + 1]; }
      c += s;
    }
  }
  g.setIndex(new THREE.BufferAttribute(tris, 1));
  return g;
}

function polygonEdges(index, sizes) {
  // every polygon edge once (quads keep their outline, without diagonals)
  const seen = new Set(), out = [];
  const add = (a, b) => {
    const key = a < b ? a * 4294967296 + b : b * 4294967296 + a;
    if (!seen.has(key)) { seen.add(key); out.push(a, b); }
  };
  if (sizes.length) {
    let c = 0;
    for (const s of sizes) { for (let k = 0; k < s; k++) add(index[c + k], index[c + (k + 1) % s]); c += s; }
  } else {
    for (let c = 0; c < index.length; c += 3) { add(index[c], index[c + 1]); add(index[c + 1], index[c + 2]); add(index[c + 2], index[c]); }
  }
  return new Uint32Array(out);
}

class Shape {
  constructor(role, vertices, index, sizes) {
    this.role = role;
    this.vertices = vertices.slice();
    this.index = index.slice();
    this.sizes = sizes.slice();
    this._surface = null;
    this._lines = null;
  }
  get surface() { return this._surface || (this._surface = surfaceGeometry(this.vertices, this.index, this.sizes)); }
  get lines() {   // line primitives: their segments; surfaces: their polygon edges
    if (!this._lines) {
      const g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(this.vertices, 3));
      g.setIndex(new THREE.BufferAttribute(this.role === "line" ? this.index : polygonEdges(this.index, this.sizes), 1));
      this._lines = g;
    }
    return this._lines;
  }
  dispose() { this._surface?.dispose(); this._lines?.dispose(); }
}

// ------------------------------------------------------------------ batches
class Batch {
  // instances of one shape drawn one way: slots 0..count-1 in the instance buffers
  constructor(scene, shape, kind, opacity) {
    this.scene = scene; this.shape = shape; this.kind = kind; this.opacity = opacity;
    this.ids = []; this.slot = new Map(); this.capacity = 0; this.object = null;
    this.grow(16);
  }
  grow(capacity) {
    const old = this.object, oldM = this.matrices, oldC = this.colours;
    const transparent = this.opacity < 1;
    if (this.kind === FILL) {
      const material = old ? old.material : new THREE.MeshLambertMaterial({ color: 0xffffff, flatShading: true,
        side: THREE.DoubleSide, transparent, opacity: this.opacity, depthWrite: !transparent });
      const mesh = new THREE.InstancedMesh(this.shape.surface, material, capacity);
      mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      mesh.instanceColor = new THREE.InstancedBufferAttribute(new Float32Array(capacity * 3), 3);
      mesh.instanceColor.setUsage(THREE.DynamicDrawUsage);
      this.matrices = mesh.instanceMatrix.array; this.colours = mesh.instanceColor.array;
      this.matrixAttr = mesh.instanceMatrix; this.colourAttr = mesh.instanceColor;
      this.object = mesh;
    } else {
      const base = this.shape.lines;
      const g = new THREE.InstancedBufferGeometry();
      g.setAttribute("position", base.getAttribute("position"));
      g.setIndex(base.getIndex());
      const mbuf = new THREE.InstancedInterleavedBuffer(new Float32Array(capacity * 16), 16, 1);
      mbuf.setUsage(THREE.DynamicDrawUsage);
      for (let k = 0; k < 4; k++) g.setAttribute(`im${k}`, new THREE.InterleavedBufferAttribute(mbuf, 4, 4 * k));
      const cattr = new THREE.InstancedBufferAttribute(new Float32Array(capacity * 3), 3);
      cattr.setUsage(THREE.DynamicDrawUsage);
      g.setAttribute("icolour", cattr);
      const material = old ? old.material : new THREE.ShaderMaterial({ vertexShader: LINE_VERTEX, fragmentShader: LINE_FRAGMENT,
        uniforms: { opacity: { value: this.opacity } }, transparent, depthWrite: !transparent });
      const lines = new THREE.LineSegments(g, material);
      this.matrices = mbuf.array; this.colours = cattr.array;
      this.matrixAttr = mbuf; this.colourAttr = cattr;
      this.object = lines;
    }
    this.object.frustumCulled = false;
    if (old) {
      this.matrices.set(oldM.subarray(0, this.ids.length * 16));
      this.colours.set(oldC.subarray(0, this.ids.length * 3));
      this.scene.remove(old);
      if (this.kind !== FILL) old.geometry.dispose(); else old.dispose();
    }
    this.capacity = capacity;
    this.scene.add(this.object);
    this.setCount();
  }
  setCount() {
    if (this.kind === FILL) this.object.count = this.ids.length; else this.object.geometry.instanceCount = this.ids.length;
    this.matrixAttr.needsUpdate = true; this.colourAttr.needsUpdate = true;
  }
  add(id, matrix, colour) {
    if (this.ids.length === this.capacity) this.grow(this.capacity * 2);
    const s = this.ids.length;
    this.ids.push(id); this.slot.set(id, s);
    this.matrices.set(matrix, s * 16); this.colours.set(colour, s * 3);
    this.setCount();
  }
  remove(id) {
    const s = this.slot.get(id), last = this.ids.length - 1;
    if (s !== last) {
      const moved = this.ids[last];
      this.ids[s] = moved; this.slot.set(moved, s);
      this.matrices.copyWithin(s * 16, last * 16, last * 16 + 16);
      this.colours.copyWithin(s * 3, last * 3, last * 3 + 3);
    }
    this.ids.pop(); this.slot.delete(id);
    this.setCount();
  }
  setMatrix(id, m) { this.matrices.set(m, this.slot.get(id) * 16); this.matrixAttr.needsUpdate = true; }
  setColour(id, c) { this.colours.set(c, this.slot.get(id) * 3); this.colourAttr.needsUpdate = true; }
  get empty() { return this.ids.length === 0; }
  dispose() {
    this.scene.remove(this.object);
    if (this.kind === FILL) { this.object.material.dispose(); this.object.dispose(); }
    else { this.object.material.dispose(); this.object.geometry.dispose(); }
  }
}

// ------------------------------------------------------------------ the viewport
export class Viewport {
  constructor(container, { onPick } = {}) {
    THREE.ColorManagement.enabled = false;   // colours as the script gives them, as the gl renderer draws them
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(BACKGROUND);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
    this.camera.position.set(4, 3, 6);
    this.scene.add(this.camera);
    for (const [from, intensity] of [[KEY_FROM, KEY], [FILL_FROM, FILL_LIGHT]]) {
      const light = new THREE.DirectionalLight(0xffffff, intensity * Math.PI);
      light.position.set(...from);
      this.camera.add(light);
      this.camera.add(light.target);   // at the camera: the light shines from `from` towards it
    }
    this.scene.add(new THREE.AmbientLight(0xffffff, AMBIENT * Math.PI));
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    // the user moving the camera leaves the scene's camera (a click alone does not)
    this.controls.addEventListener("start", () => { this.orbiting = true; });
    this.controls.addEventListener("end", () => { this.orbiting = false; });
    this.controls.addEventListener("change", () => {
      if (this.orbiting && this.useSceneCamera) { this.useSceneCamera = false; this.onCameraMode?.(false); }
      this.requestRender();
    });
    this.shapes = new Map();       // geometry id -> Shape
    this.instances = new Map();    // instance id -> {gid, look, batch}
    this.batches = new Map();      // key -> Batch
    this.highlighted = new Set();
    this.sceneCamera = null;
    this.useSceneCamera = true;
    this.onPick = onPick;
    this.frame = 0;
    this.stats = { packets: 0, bytes: 0, renders: 0, frameRenders: 0, lastBytes: 0, renderTimes: [] };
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

  // ---------------------------------------------------------------- packets
  apply({ header, sections }, bytes = 0) {
    if (header.type === "scene") this.clear();
    const S = sections;
    // 1. new geometries
    let v = 0, x = 0, z = 0;
    for (const g of header.geometries) {
      this.shapes.get(g.id)?.dispose();
      this.shapes.set(g.id, new Shape(g.role, S["geometry.vertices"].subarray(v, v + g.vertices),
        S["geometry.index"].subarray(x, x + g.index), S["geometry.sizes"].subarray(z, z + g.sizes)));
      v += g.vertices; x += g.index; z += g.sizes;
    }
    // 2. instances removed, 3. added
    if (header.removed) for (const id of S["removed.id"]) this.removeInstance(id);
    if (header.added) {
      const ids = S["added.id"], gids = S["added.geometry"], looks = S["added.look"], ms = S["added.matrix"];
      for (let k = 0; k < ids.length; k++) this.addInstance(ids[k], gids[k], looks.subarray(k * 5, k * 5 + 5), ms.subarray(k * 16, k * 16 + 16));
    }
    // 4. new geometry for some, 5. new looks, 6. new matrices
    if (header.reshaped) {
      const ids = S["reshaped.id"], gids = S["reshaped.geometry"];
      for (let k = 0; k < ids.length; k++) {
        const inst = this.instances.get(ids[k]);
        const m = inst.batch.matrices.slice(inst.batch.slot.get(ids[k]) * 16, inst.batch.slot.get(ids[k]) * 16 + 16);
        this.removeInstance(ids[k]);
        this.addInstance(ids[k], gids[k], inst.look, m);
      }
    }
    if (header.looks) {
      const ids = S["looks.id"], looks = S["looks.look"];
      for (let k = 0; k < ids.length; k++) {
        const inst = this.instances.get(ids[k]);
        const look = looks.slice(k * 5, k * 5 + 5);
        if (this.batchKey(inst.gid, look) !== inst.batch.key) {
          const m = inst.batch.matrices.slice(inst.batch.slot.get(ids[k]) * 16, inst.batch.slot.get(ids[k]) * 16 + 16);
          this.removeInstance(ids[k]);
          this.addInstance(ids[k], inst.gid, look, m);
        } else {
          inst.look = look;
          inst.batch.setColour(ids[k], this.colourOf(ids[k], look));
        }
      }
    }
    if (header.moved) {
      const ids = S["moved.id"], ms = S["moved.matrix"];
      for (let k = 0; k < ids.length; k++) this.instances.get(ids[k]).batch.setMatrix(ids[k], ms.subarray(k * 16, k * 16 + 16));
    }
    // 7. geometries no instance uses any more
    for (const gid of header.drop) { this.shapes.get(gid)?.dispose(); this.shapes.delete(gid); }
    if ("camera" in header) { this.sceneCamera = header.camera; if (this.useSceneCamera) this.applySceneCamera(); }
    this.frame = header.frame;
    this.stats.packets += 1; this.stats.bytes += bytes; this.stats.lastBytes = bytes;
    this.newFrame = true;
    this.requestRender();
  }

  batchKey(gid, look) {
    const kind = look[4], op = Math.round(look[3] * 64) / 64;
    return `${gid}:${kind}:${op}`;
  }

  colourOf(id, look) {
    if (!this.highlighted.has(id)) return [look[0], look[1], look[2]];
    return [0.2 * look[0] + 0.8 * HIGHLIGHT[0], 0.2 * look[1] + 0.8 * HIGHLIGHT[1], 0.2 * look[2] + 0.8 * HIGHLIGHT[2]];
  }

  addInstance(id, gid, look, matrix) {
    look = Float32Array.from(look);
    const key = this.batchKey(gid, look);
    let batch = this.batches.get(key);
    if (!batch) {
      const kind = look[4] === LINE ? LINE : look[4] === WIRE ? WIRE : FILL;
      batch = new Batch(this.scene, this.shapes.get(gid), kind, Math.round(look[3] * 64) / 64);
      batch.key = key;
      this.batches.set(key, batch);
    }
    batch.add(id, matrix, this.colourOf(id, look));
    this.instances.set(id, { gid, look, batch });
  }

  removeInstance(id) {
    const inst = this.instances.get(id);
    if (!inst) return;
    inst.batch.remove(id);
    if (inst.batch.empty) { inst.batch.dispose(); this.batches.delete(inst.batch.key); }
    this.instances.delete(id);
  }

  clear() {
    for (const b of this.batches.values()) b.dispose();
    for (const s of this.shapes.values()) s.dispose();
    this.batches.clear(); this.shapes.clear(); this.instances.clear(); this.highlighted.clear();
  }

  // ---------------------------------------------------------------- highlighting
  highlight(ids) {
    const before = this.highlighted;
    this.highlighted = new Set(ids);
    for (const id of before) if (!this.highlighted.has(id)) this.recolour(id);
    for (const id of this.highlighted) if (!before.has(id)) this.recolour(id);
    this.requestRender();
  }

  recolour(id) {
    const inst = this.instances.get(id);
    if (inst) inst.batch.setColour(id, this.colourOf(id, inst.look));
  }

  // ---------------------------------------------------------------- camera
  setFraming({ eye, target, up, fov }) {
    this.camera.up.set(...up);
    this.camera.position.set(...eye);
    this.camera.fov = fov;
    this.controls.target.set(...target);
    this.controls.update();
    this.camera.updateProjectionMatrix();
    this.requestRender();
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
    this.requestRender();
  }

  setSceneCamera(on) {
    this.useSceneCamera = on;
    if (on) this.applySceneCamera();
  }

  // ---------------------------------------------------------------- picking
  listenForClicks() {
    const el = this.renderer.domElement;
    let down = null;
    el.addEventListener("pointerdown", (ev) => { down = { x: ev.clientX, y: ev.clientY, t: performance.now() }; });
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
  requestRender() {
    if (this.pendingRender) return;
    this.pendingRender = true;
    requestAnimationFrame(() => { this.pendingRender = false; this.render(); });
  }

  render() {
    const d = Math.max(this.camera.position.distanceTo(this.controls.target), 1e-4);
    this.camera.near = d / 1000; this.camera.far = d * 1000;
    this.camera.updateProjectionMatrix();
    this.renderer.render(this.scene, this.camera);
    this.stats.renders += 1;
    if (this.newFrame) {
      this.newFrame = false;
      this.stats.frameRenders += 1;
      this.stats.renderTimes.push(performance.now());
      if (this.stats.renderTimes.length > 1000) this.stats.renderTimes.splice(0, 500);
      this.onFrameDrawn?.(this.frame);
    }
  }
}
