// Batches: every instance of one geometry drawn one way (filled, wireframe or lines; one opacity; one
// side) is one batch, drawn in one call.
//
// Small geometries (a cube, a line, up to MERGE_LIMIT vertices) are *merged*: each instance's vertices
// are written into one buffer already moved to world space, with the instance's colour per vertex.
// Moving an instance rewrites its few vertices, and only the changed ranges are uploaded. Software
// WebGL (SwiftShader, which headless Chromium uses) draws 10,000 merged cubes four times faster than
// 10,000 instances of one, and a GPU draws them as fast; large geometries (a sphere of 500 vertices,
// a hill) are drawn as instances of one mesh instead, so their vertices are stored once.
//
// Filled surfaces are flat-shaded from screen-space derivatives, so their vertices can be shared by
// the faces around them: a cube's 24 corner vertices are welded into its 8 corners. Closed surfaces
// whose faces all turn outwards are drawn front faces only (the server says which: `orientation`).
import * as THREE from "three";

export const FILL = 0, WIRE = 1, LINE = 2;
export const MERGE_LIMIT = 256;

// ------------------------------------------------------------------ geometry
function fanTriangles(index, sizes) {
  if (!sizes.length) return index;
  let n = 0;
  for (const s of sizes) n += Math.max(0, s - 2) * 3;
  const tris = new Uint32Array(n);
  let at = 0, c = 0;
  for (const s of sizes) {
    for (let k = 1; k + 1 < s; k++) { tris[at++] = index[c]; tris[at++] = index[c + k]; tris[at++] = index[c + k + 1]; }
    c += s;
  }
  return tris;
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

function weld(vertices, index) {
  // vertices at the same place become one (flat shading does not need them apart)
  const at = new Map(), remap = new Uint32Array(vertices.length / 3), out = [];
  for (let j = 0; j < remap.length; j++) {
    const key = `${vertices[j * 3]},${vertices[j * 3 + 1]},${vertices[j * 3 + 2]}`;
    let k = at.get(key);
    if (k === undefined) { k = out.length / 3; at.set(key, k); out.push(vertices[j * 3], vertices[j * 3 + 1], vertices[j * 3 + 2]); }
    remap[j] = k;
  }
  return { vertices: new Float32Array(out), index: index.map((i) => remap[i]) };
}

// one geometry as the server sent it, with the forms batches draw it in (made when first needed)
export class Shape {
  constructor(role, vertices, index, sizes, orientation = 0) {
    this.role = role;
    this.vertices = vertices.slice();
    this.index = index.slice();
    this.sizes = sizes.slice();
    this.orientation = orientation;
    this.forms = new Map();
  }
  get count() { return this.vertices.length / 3; }
  box() {   // the local bounding box (a THREE.Box3), made once
    if (!this.bounds) this.bounds = new THREE.Box3().setFromArray(this.vertices);
    return this.bounds;
  }
  // {vertices, index} for a kind: welded triangles (FILL), polygon edges (WIRE), segments (LINE)
  form(kind) {
    let f = this.forms.get(kind);
    if (!f) {
      if (kind === FILL) f = weld(this.vertices, fanTriangles(this.index, this.sizes));
      else f = { vertices: this.vertices, index: this.role === "line" ? this.index : polygonEdges(this.index, this.sizes) };
      this.forms.set(kind, f);
    }
    return f;
  }
  dispose() { for (const f of this.forms.values()) f.geometry?.dispose(); }
}

export function material(kind, opacity, side) {
  const transparent = opacity < 1;
  const common = { transparent, opacity, depthWrite: !transparent };
  if (kind === FILL) return new THREE.MeshLambertMaterial({ ...common, color: 0xffffff, flatShading: true, side, vertexColors: true });
  return new THREE.LineBasicMaterial({ ...common, color: 0xffffff, vertexColors: true });
}

// a projected point (normalised device coordinates) in the picture, in front of the camera
function inPicture(p) { return Math.abs(p.x) <= 1.0001 && Math.abs(p.y) <= 1.0001 && p.z <= 1 && p.z >= -1; }

export function determinant(m) {
  // of a column-major 4x4 matrix's upper 3x3: negative for a mirroring transform
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
}

// ------------------------------------------------------------------ batches
class Batch {
  // slots 0..count-1 hold the instances; a removed one's slot takes the last instance
  constructor(scene, shape, kind, opacity, side) {
    this.scene = scene; this.shape = shape; this.kind = kind; this.opacity = opacity; this.side = side;
    this.ids = []; this.slot = new Map(); this.capacity = 0; this.object = null;
    this.matrices = new Float32Array(0);
  }
  get empty() { return this.ids.length === 0; }
  matrixOf(id) { const s = this.slot.get(id) * 16; return this.matrices.slice(s, s + 16); }
  add(id, matrix, colour) {
    if (this.ids.length === this.capacity) this.grow(Math.max(16, this.capacity * 2));
    const s = this.ids.length;
    this.ids.push(id); this.slot.set(id, s);
    this.write(s, matrix, colour);
    this.resized();
  }
  remove(id) {
    const s = this.slot.get(id), last = this.ids.length - 1;
    if (s !== last) {
      const moved = this.ids[last];
      this.ids[s] = moved; this.slot.set(moved, s);
      this.move(last, s);
    }
    this.ids.pop(); this.slot.delete(id);
    this.resized();
  }
  setMatrix(id, m) { this.writeMatrix(this.slot.get(id), m); }
  // whether every instance projects inside the picture, for a view-projection matrix (its box corners)
  inside(viewProjection) {
    const local = this.shape.box(), m = new THREE.Matrix4(), p = new THREE.Vector3();
    for (let s = 0; s < this.ids.length; s++) {
      m.multiplyMatrices(viewProjection, m.fromArray(this.matrices, s * 16));
      for (let k = 0; k < 8; k++) {
        p.set(k & 1 ? local.max.x : local.min.x, k & 2 ? local.max.y : local.min.y, k & 4 ? local.max.z : local.min.z).applyMatrix4(m);
        if (!inPicture(p)) return false;
      }
    }
    return true;
  }
  // grow a THREE.Box3 to hold every instance (world space)
  expand(box) {
    const local = this.shape.box(), m = new THREE.Matrix4(), b = new THREE.Box3();
    for (let s = 0; s < this.ids.length; s++) box.union(b.copy(local).applyMatrix4(m.fromArray(this.matrices, s * 16)));
  }
  // each instance's world box, in turn (the box passed is reused)
  eachBox(fn) {
    const local = this.shape.box(), m = new THREE.Matrix4(), b = new THREE.Box3();
    for (let s = 0; s < this.ids.length; s++) fn(b.copy(local).applyMatrix4(m.fromArray(this.matrices, s * 16)));
  }
  setColour(id, c) { this.writeColour(this.slot.get(id), c); }
  write(s, m, c) { this.writeMatrix(s, m); this.writeColour(s, c); }
}

// instances of a small geometry, merged into one buffer in world space
export class MergedBatch extends Batch {
  constructor(scene, shape, kind, opacity, side) {
    super(scene, shape, kind, opacity, side);
    const f = shape.form(kind);
    this.local = f.vertices; this.localIndex = f.index;
    this.nv = f.vertices.length / 3; this.ni = f.index.length;
    this.dirty = new Set();
    this.material = material(kind, opacity, side);
    this.grow(16);
  }
  grow(capacity) {
    const nv = this.nv, ni = this.ni, n = this.ids.length;
    const positions = new Float32Array(capacity * nv * 3), colours = new Float32Array(capacity * nv * 3);
    const index = new Uint32Array(capacity * ni), matrices = new Float32Array(capacity * 16);
    for (let k = 0; k < capacity; k++) for (let j = 0; j < ni; j++) index[k * ni + j] = this.localIndex[j] + k * nv;
    if (this.object) {
      positions.set(this.positions.subarray(0, n * nv * 3)); colours.set(this.colours.subarray(0, n * nv * 3));
      matrices.set(this.matrices.subarray(0, n * 16));
      this.scene.remove(this.object); this.object.geometry.dispose();
    }
    const g = new THREE.BufferGeometry();
    this.positionAttr = new THREE.BufferAttribute(positions, 3).setUsage(THREE.DynamicDrawUsage);
    this.colourAttr = new THREE.BufferAttribute(colours, 3).setUsage(THREE.DynamicDrawUsage);
    g.setAttribute("position", this.positionAttr);
    g.setAttribute("color", this.colourAttr);
    g.setIndex(new THREE.BufferAttribute(index, 1));
    this.positions = positions; this.colours = colours; this.matrices = matrices; this.capacity = capacity;
    this.object = this.kind === FILL ? new THREE.Mesh(g, this.material) : new THREE.LineSegments(g, this.material);
    this.object.castShadow = this.object.receiveShadow = this.kind === FILL;   // (the key's, lights.js)
    this.object.frustumCulled = false;
    this.object.matrixAutoUpdate = false;
    this.scene.add(this.object);
    this.dirty.clear();
    this.whole = true;
    this.resized();
  }
  resized() { this.object.geometry.setDrawRange(0, this.ids.length * this.ni); }
  inside(viewProjection) {   // every vertex, as it is at hand in world space
    const P = this.positions, n = this.ids.length * this.nv * 3, p = new THREE.Vector3();
    for (let j = 0; j < n; j += 3) if (!inPicture(p.set(P[j], P[j + 1], P[j + 2]).applyMatrix4(viewProjection))) return false;
    return true;
  }
  expand(box) {   // the world positions are at hand: no matrix products
    const P = this.positions, n = this.ids.length * this.nv * 3;
    let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity;
    for (let j = 0; j < n; j += 3) {
      const x = P[j], y = P[j + 1], z = P[j + 2];
      if (x < x0) x0 = x; if (x > x1) x1 = x; if (y < y0) y0 = y; if (y > y1) y1 = y; if (z < z0) z0 = z; if (z > z1) z1 = z;
    }
    if (n) { box.expandByPoint(new THREE.Vector3(x0, y0, z0)); box.expandByPoint(new THREE.Vector3(x1, y1, z1)); }
  }
  writeMatrix(s, m) {
    this.matrices.set(m, s * 16);
    const L = this.local, P = this.positions, nv = this.nv, o = s * nv * 3;
    const a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9], i = m[10];
    const x0 = m[12], y0 = m[13], z0 = m[14];
    for (let j = 0; j < nv; j++) {
      const x = L[j * 3], y = L[j * 3 + 1], z = L[j * 3 + 2], p = o + j * 3;
      P[p] = a * x + d * y + g * z + x0; P[p + 1] = b * x + e * y + h * z + y0; P[p + 2] = c * x + f * y + i * z + z0;
    }
    this.dirty.add(s);
  }
  writeColour(s, c) {
    const C = this.colours, o = s * this.nv * 3;
    for (let j = 0; j < this.nv; j++) { C[o + j * 3] = c[0]; C[o + j * 3 + 1] = c[1]; C[o + j * 3 + 2] = c[2]; }
    this.dirty.add(s);
  }
  move(from, to) {
    const w = this.nv * 3;
    this.positions.copyWithin(to * w, from * w, from * w + w);
    this.colours.copyWithin(to * w, from * w, from * w + w);
    this.matrices.copyWithin(to * 16, from * 16, from * 16 + 16);
    this.dirty.add(to);
  }
  // before drawing: upload the slots written since the last draw (runs of slots as one range)
  flush() {
    if (!this.dirty.size && !this.whole) return;
    const w = this.nv * 3;
    for (const attr of [this.positionAttr, this.colourAttr]) {
      attr.clearUpdateRanges();
      if (!this.whole && this.dirty.size <= 256) {
        const slots = [...this.dirty].sort((p, q) => p - q);
        let start = slots[0], end = slots[0];
        for (let k = 1; k <= slots.length; k++) {
          if (k < slots.length && slots[k] === end + 1) { end = slots[k]; continue; }
          attr.addUpdateRange(start * w, (end - start + 1) * w);
          if (k < slots.length) start = end = slots[k];
        }
      }
      attr.needsUpdate = true;
    }
    this.dirty.clear();
    this.whole = false;
  }
  dispose() { this.scene.remove(this.object); this.object.geometry.dispose(); this.material.dispose(); }
}

// instances of a large geometry: one mesh, drawn once per instance (three.js InstancedMesh)
export class InstancedBatch extends Batch {
  constructor(scene, shape, kind, opacity, side) {
    super(scene, shape, kind, opacity, side);
    const f = shape.form(FILL);
    if (!f.geometry) {
      f.geometry = new THREE.BufferGeometry();
      f.geometry.setAttribute("position", new THREE.BufferAttribute(f.vertices, 3));
      f.geometry.setIndex(new THREE.BufferAttribute(f.index, 1));
    }
    this.material = material(FILL, opacity, side);
    this.material.vertexColors = false;
    this.grow(16);
  }
  grow(capacity) {
    const old = this.object, n = this.ids.length;
    const mesh = new THREE.InstancedMesh(this.shape.form(FILL).geometry, this.material, capacity);
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    mesh.instanceColor = new THREE.InstancedBufferAttribute(new Float32Array(capacity * 3), 3).setUsage(THREE.DynamicDrawUsage);
    if (old) {
      mesh.instanceMatrix.array.set(old.instanceMatrix.array.subarray(0, n * 16));
      mesh.instanceColor.array.set(old.instanceColor.array.subarray(0, n * 3));
      this.scene.remove(old); old.dispose();
    }
    mesh.frustumCulled = false;
    mesh.castShadow = mesh.receiveShadow = true;
    this.object = mesh; this.matrices = mesh.instanceMatrix.array; this.capacity = capacity;
    this.scene.add(mesh);
    this.resized();
  }
  resized() {
    this.object.count = this.ids.length;
    this.object.instanceMatrix.needsUpdate = true; this.object.instanceColor.needsUpdate = true;
  }
  writeMatrix(s, m) { this.matrices.set(m, s * 16); this.object.instanceMatrix.needsUpdate = true; }
  writeColour(s, c) { this.object.instanceColor.array.set(c, s * 3); this.object.instanceColor.needsUpdate = true; }
  move(from, to) {
    this.matrices.copyWithin(to * 16, from * 16, from * 16 + 16);
    this.object.instanceColor.array.copyWithin(to * 3, from * 3, from * 3 + 3);
  }
  flush() {}
  dispose() { this.scene.remove(this.object); this.object.dispose(); this.material.dispose(); }
}

// the batch for an instance of `shape` drawn as `kind`: merged when small, else instanced
export function makeBatch(scene, shape, kind, opacity, side) {
  const Kind = kind === FILL && shape.count > MERGE_LIMIT ? InstancedBatch : MergedBatch;
  return new Kind(scene, shape, kind, opacity, side);
}
