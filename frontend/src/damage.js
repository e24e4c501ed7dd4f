// Where a frame of the moving layer can change the picture: a grid of tiles over the drawing buffer.
//
// In: the drawing buffer's size, and world boxes (what moves) and ground rectangles (where what moves casts
// its shadows), each seen through the camera. Out: the tiles they may reach, marked, and those tiles as
// quads in normalised device coordinates, to copy the still layer's picture over them. A frame draws again
// only the tiles of what moves now and of what moved in the frame before (layers.js); elsewhere the
// picture kept on the canvas is already the frame's. A box partly behind the camera reaches everywhere.
import * as THREE from "three";

export const TILE = 32;       // pixels a side
export const MARGIN = 2;      // pixels past a projected box that drawing can reach (anti-aliased edges)

export class Damage {
  constructor(width, height) {
    this.width = width; this.height = height;
    this.columns = Math.ceil(width / TILE); this.rows = Math.ceil(height / TILE);
    this.marked = new Uint8Array(this.columns * this.rows);
    this.whole = false;
  }

  copy() {
    const d = new Damage(this.width, this.height);
    d.marked.set(this.marked); d.whole = this.whole;
    return d;
  }

  get count() { return this.whole ? this.marked.length : this.marked.reduce((n, m) => n + m, 0); }

  // mark every tile: the whole picture is drawn again
  all() { this.whole = true; this.marked.fill(1); }

  // mark the tiles of another damage of the same size
  add(other) {
    if (other.whole) this.all();
    else for (let k = 0; k < this.marked.length; k++) this.marked[k] |= other.marked[k];
  }

  // mark the tiles a rectangle of pixels (x from the left, y from the bottom) reaches
  rect(x0, y0, x1, y1) {
    const c0 = Math.max(0, Math.floor((x0 - MARGIN) / TILE)), c1 = Math.min(this.columns - 1, Math.floor((x1 + MARGIN) / TILE));
    const r0 = Math.max(0, Math.floor((y0 - MARGIN) / TILE)), r1 = Math.min(this.rows - 1, Math.floor((y1 + MARGIN) / TILE));
    for (let r = r0; r <= r1; r++) for (let c = c0; c <= c1; c++) this.marked[r * this.columns + c] = 1;
  }

  // mark the tiles that world points, seen through `viewProjection` (a THREE.Matrix4), reach: the
  // rectangle around where they project (everything when one is behind the camera's near plane)
  points(viewProjection, points) {
    if (this.whole) return;
    const e = viewProjection.elements;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const [x, y, z] of points) {
      const w = e[3] * x + e[7] * y + e[11] * z + e[15];
      const cz = e[2] * x + e[6] * y + e[10] * z + e[14];
      if (!(w > 0) || cz < -w) { this.all(); return; }
      const px = ((e[0] * x + e[4] * y + e[8] * z + e[12]) / w + 1) / 2 * this.width;
      const py = ((e[1] * x + e[5] * y + e[9] * z + e[13]) / w + 1) / 2 * this.height;
      if (px < x0) x0 = px; if (px > x1) x1 = px; if (py < y0) y0 = py; if (py > y1) y1 = py;
    }
    if (x1 < 0 || y1 < 0 || x0 > this.width || y0 > this.height) return;   // out of the picture
    this.rect(x0, y0, x1, y1);
  }

  // a world box (THREE.Box3)
  box(viewProjection, b) {
    const c = [];
    for (let k = 0; k < 8; k++) c.push([k & 1 ? b.max.x : b.min.x, k & 2 ? b.max.y : b.min.y, k & 4 ? b.max.z : b.min.z]);
    this.points(viewProjection, c);
  }

  // a rectangle of the ground plane y = groundY, [x0, z0, x1, z1]
  ground(viewProjection, [x0, z0, x1, z1], groundY) {
    this.points(viewProjection, [[x0, groundY, z0], [x1, groundY, z0], [x0, groundY, z1], [x1, groundY, z1]]);
  }

  // the marked tiles as quads (two triangles each, a run of a row's tiles as one), into `position` (x, y, 0
  // in normalised device coordinates) and `uv` (0 to 1): the number of vertices written
  quads(position, uv) {
    let n = 0;
    const W = this.width, H = this.height;
    for (let r = 0; r < this.rows; r++) {
      for (let c = 0; c < this.columns; c++) {
        if (!this.marked[r * this.columns + c]) continue;
        let end = c;
        while (end + 1 < this.columns && this.marked[r * this.columns + end + 1]) end++;
        const u0 = c * TILE / W, u1 = Math.min((end + 1) * TILE, W) / W, v0 = r * TILE / H, v1 = Math.min((r + 1) * TILE, H) / H;
        for (const [u, v] of [[u0, v0], [u1, v0], [u1, v1], [u0, v0], [u1, v1], [u0, v1]]) {
          position[n * 3] = u * 2 - 1; position[n * 3 + 1] = v * 2 - 1; position[n * 3 + 2] = 0;
          uv[n * 2] = u; uv[n * 2 + 1] = v;
          n++;
        }
        c = end;
      }
    }
    return n;
  }
}

// a quad mesh to hold the quads of a damage of a drawing buffer's size (its draw range set by `fill`)
export function patchGeometry(width, height) {
  const n = Math.ceil(width / TILE) * Math.ceil(height / TILE) * 6;
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(new Float32Array(n * 3), 3).setUsage(THREE.DynamicDrawUsage));
  g.setAttribute("uv", new THREE.BufferAttribute(new Float32Array(n * 2), 2).setUsage(THREE.DynamicDrawUsage));
  return g;
}

// write a damage's quads into a patch geometry
export function fill(geometry, damage) {
  const p = geometry.attributes.position, uv = geometry.attributes.uv;
  const n = damage.quads(p.array, uv.array);
  p.clearUpdateRanges(); uv.clearUpdateRanges();
  p.addUpdateRange(0, n * 3); uv.addUpdateRange(0, n * 2);
  p.needsUpdate = true; uv.needsUpdate = true;
  geometry.setDrawRange(0, n);
  return n;
}
