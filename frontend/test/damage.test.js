// Where a frame of the moving layer can change the picture (src/damage.js): the tiles boxes and ground
// rectangles reach as the camera sees them, and those tiles as the quads the still picture is copied over.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { Damage, MARGIN, TILE, fill, patchGeometry } from "../src/damage.js";

const W = 640, H = 480;
function view() {
  const camera = new THREE.PerspectiveCamera(45, W / H, 0.1, 100);
  camera.position.set(0, 2, 10);
  camera.lookAt(0, 0, 0);
  camera.updateMatrixWorld();
  return { camera, vp: new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse) };
}
function pixel(camera, p) {   // from the left and from the bottom, as GL counts
  const q = new THREE.Vector3(...p).project(camera);
  return [(q.x + 1) / 2 * W, (q.y + 1) / 2 * H];
}
const tileOf = ([x, y]) => Math.floor(y / TILE) * Math.ceil(W / TILE) + Math.floor(x / TILE);

test("a box marks the tiles around where it is seen, and no others", () => {
  const { camera, vp } = view(), d = new Damage(W, H);
  const box = new THREE.Box3(new THREE.Vector3(-0.5, 0, -0.5), new THREE.Vector3(0.5, 1, 0.5));
  d.box(vp, box);
  // every corner's tile is marked; a tile far from the box is not
  for (let k = 0; k < 8; k++) {
    const c = [k & 1 ? 0.5 : -0.5, k & 2 ? 1 : 0, k & 4 ? 0.5 : -0.5];
    assert.equal(d.marked[tileOf(pixel(camera, c))], 1);
  }
  assert.equal(d.marked[tileOf([5, 5])], 0);
  // the marked tiles are those the projected rectangle, widened by the margin, overlaps
  const px = [];
  for (let k = 0; k < 8; k++) px.push(pixel(camera, [k & 1 ? 0.5 : -0.5, k & 2 ? 1 : 0, k & 4 ? 0.5 : -0.5]));
  const x0 = Math.min(...px.map((p) => p[0])) - MARGIN, x1 = Math.max(...px.map((p) => p[0])) + MARGIN;
  const y0 = Math.min(...px.map((p) => p[1])) - MARGIN, y1 = Math.max(...px.map((p) => p[1])) + MARGIN;
  const expected = (Math.floor(x1 / TILE) - Math.floor(x0 / TILE) + 1) * (Math.floor(y1 / TILE) - Math.floor(y0 / TILE) + 1);
  assert.equal(d.count, expected);
  assert.ok(d.count < d.marked.length / 4);
});

test("a box behind the camera reaches everywhere; one out of the picture nowhere", () => {
  const { vp } = view();
  const behind = new Damage(W, H);
  behind.box(vp, new THREE.Box3(new THREE.Vector3(-1, 0, 9), new THREE.Vector3(1, 1, 12)));
  assert.equal(behind.whole, true);
  assert.equal(behind.count, behind.marked.length);
  const aside = new Damage(W, H);
  aside.box(vp, new THREE.Box3(new THREE.Vector3(40, 0, 0), new THREE.Vector3(41, 1, 1)));
  assert.equal(aside.count, 0);
});

test("a ground rectangle marks where it is seen", () => {
  const { camera, vp } = view(), d = new Damage(W, H);
  d.ground(vp, [1, -1, 2, 1], -0.01);
  assert.equal(d.marked[tileOf(pixel(camera, [1.5, -0.01, 0]))], 1);
  assert.equal(d.marked[tileOf(pixel(camera, [-1.5, -0.01, 0]))], 0);
});

test("the quads cover exactly the marked tiles, a row's run as one quad", () => {
  let seed = 3;
  const next = () => ((seed = (seed * 1664525 + 1013904223) >>> 0) / 2 ** 32);
  for (let trial = 0; trial < 20; trial++) {
    const d = new Damage(W + trial * 7, H - trial * 5);
    for (let k = 0; k < d.marked.length; k++) d.marked[k] = next() < 0.3 ? 1 : 0;
    const g = patchGeometry(d.width, d.height), n = fill(g, d);
    const p = g.attributes.position.array, uv = g.attributes.uv.array;
    const covered = new Uint8Array(d.marked.length);
    let runs = 0;
    for (let r = 0; r < d.rows; r++) for (let c = 0; c < d.columns; c++) {
      if (d.marked[r * d.columns + c] && (c === 0 || !d.marked[r * d.columns + c - 1])) runs++;
    }
    assert.equal(n, runs * 6);
    for (let q = 0; q < n; q += 6) {
      const xs = [], ys = [];
      for (let v = q; v < q + 6; v++) {
        xs.push((p[v * 3] + 1) / 2 * d.width); ys.push((p[v * 3 + 1] + 1) / 2 * d.height);
        assert.ok(Math.abs(uv[v * 2] - (p[v * 3] + 1) / 2) < 1e-6 && Math.abs(uv[v * 2 + 1] - (p[v * 3 + 1] + 1) / 2) < 1e-6);
      }
      const c0 = Math.round(Math.min(...xs) / TILE), c1 = Math.ceil(Math.max(...xs) / TILE - 1e-6) - 1;
      const r0 = Math.round(Math.min(...ys) / TILE);
      assert.ok(Math.max(...xs) <= d.width + 1e-3 && Math.max(...ys) <= d.height + 1e-3);
      for (let c = c0; c <= c1; c++) { assert.equal(covered[r0 * d.columns + c], 0); covered[r0 * d.columns + c] = 1; }
    }
    assert.deepEqual(covered, d.marked);
  }
});

test("damages add up; a copy is its own", () => {
  const a = new Damage(W, H), b = new Damage(W, H);
  a.rect(0, 0, 10, 10); b.rect(600, 400, 610, 410);
  const both = a.copy();
  both.add(b);
  assert.equal(both.count, a.count + b.count);
  assert.equal(a.count, 1);
  b.all();
  both.add(b);
  assert.equal(both.whole, true);
});
