// Batches (src/batches.js): the forms a geometry is drawn in, instances merged in world space or drawn as
// instances of one mesh, slots kept dense as instances come and go, bounds.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { FILL, InstancedBatch, LINE, MERGE_LIMIT, MergedBatch, Shape, WIRE, determinant, makeBatch } from "../src/batches.js";

// a unit quad (one polygon of four corners) and a cube of six quads with 24 corners
const quad = () => new Shape("surface", new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]), new Uint32Array([0, 1, 2, 3]), new Uint32Array([4]));
function cube() {
  const v = [], idx = [], sizes = [];
  const faces = [[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]],
    [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]], [[1, 0, 0], [1, 0, 1], [1, 1, 1], [1, 1, 0]],
    [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]], [[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]]];
  for (const f of faces) { for (const p of f) { idx.push(v.length / 3); v.push(...p); } sizes.push(4); }
  return new Shape("surface", new Float32Array(v), new Uint32Array(idx), new Uint32Array(sizes), 1);
}
const translation = (x, y, z) => new THREE.Matrix4().makeTranslation(x, y, z).toArray();

test("polygons are fanned into triangles, welded for flat shading, and outlined without diagonals", () => {
  const fill = quad().form(FILL);
  assert.deepEqual([...fill.index], [0, 1, 2, 0, 2, 3]);
  const c = cube().form(FILL);
  assert.equal(c.vertices.length / 3, 8);                   // 24 corners welded into 8
  assert.equal(c.index.length, 36);
  const wire = cube().form(WIRE);
  assert.equal(wire.index.length / 2, 24);                  // each face's 4 edges (shared ones apart by corner)
  assert.equal(quad().form(WIRE).index.length / 2, 4);     // no diagonal
});

test("a merged batch writes its instances in world space and keeps its slots dense", () => {
  const scene = new THREE.Scene();
  const b = makeBatch(scene, quad(), FILL, 1, THREE.DoubleSide);
  assert.ok(b instanceof MergedBatch);
  for (let k = 0; k < 20; k++) b.add(100 + k, translation(k, 0, 0), [1, 0, 0]);   // past its first capacity
  assert.equal(b.ids.length, 20);
  const nv = b.nv;
  assert.equal(b.positions[b.slot.get(107) * nv * 3], 7);   // corner 0 of the 8th at x = 7
  b.remove(103);                                            // the last instance takes its slot
  assert.equal(b.ids.length, 19);
  assert.equal(b.slot.get(119), 3);
  assert.equal(b.positions[3 * nv * 3], 19);
  assert.deepEqual([...b.matrixOf(119)], translation(19, 0, 0));
  b.setColour(119, [0, 0, 1]);
  assert.deepEqual([...b.colours.subarray(3 * nv * 3, 3 * nv * 3 + 3)], [0, 0, 1]);
  assert.equal(b.object.geometry.drawRange.count, 19 * b.ni);
  const box = new THREE.Box3();
  b.expand(box);
  assert.deepEqual([box.min.x, box.max.x, box.max.y], [0, 20, 1]);
});

test("a merged batch uploads only the slots written since it was drawn", () => {
  const b = makeBatch(new THREE.Scene(), quad(), FILL, 1, THREE.DoubleSide);
  for (let k = 0; k < 10; k++) b.add(k, translation(k, 0, 0), [1, 1, 1]);
  b.flush();
  b.setMatrix(4, translation(40, 0, 0));
  b.setMatrix(5, translation(50, 0, 0));
  b.setMatrix(8, translation(80, 0, 0));
  b.flush();
  const w = b.nv * 3;
  assert.deepEqual(b.positionAttr.updateRanges, [{ start: 4 * w, count: 2 * w }, { start: 8 * w, count: w }]);
});

test("large geometries are drawn as instances of one mesh", () => {
  const n = MERGE_LIMIT + 4, v = new Float32Array(n * 3), idx = [];
  for (let k = 0; k < n; k++) v.set([Math.cos(k), Math.sin(k), k / n], k * 3);
  for (let k = 1; k + 1 < n; k++) idx.push(0, k, k + 1);
  const shape = new Shape("surface", v, new Uint32Array(idx), new Uint32Array(0));
  const b = makeBatch(new THREE.Scene(), shape, FILL, 1, THREE.FrontSide);
  assert.ok(b instanceof InstancedBatch);
  b.add(1, translation(5, 0, 0), [1, 0, 0]);
  b.add(2, translation(-5, 0, 0), [0, 1, 0]);
  b.remove(1);
  assert.equal(b.object.count, 1);
  assert.deepEqual([...b.matrixOf(2)], translation(-5, 0, 0));
  const box = new THREE.Box3();
  b.expand(box);
  assert.ok(box.max.x <= -3.9 && box.min.x >= -6.1);
  // lines and wireframes are always merged
  assert.ok(makeBatch(new THREE.Scene(), shape, WIRE, 1, THREE.DoubleSide) instanceof MergedBatch);
  const line = new Shape("line", new Float32Array([0, 0, 0, 1, 0, 0]), new Uint32Array([0, 1]), new Uint32Array(0));
  assert.ok(makeBatch(new THREE.Scene(), line, LINE, 1, THREE.DoubleSide).object.isLineSegments);
});

test("whether every instance projects inside the picture", () => {
  const b = makeBatch(new THREE.Scene(), quad(), FILL, 1, THREE.DoubleSide);
  b.add(1, translation(-0.5, -0.5, 0), [1, 1, 1]);
  const camera = new THREE.PerspectiveCamera(60, 1, 0.1, 100);
  camera.position.set(0, 0, 3);
  camera.updateMatrixWorld();
  const vp = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
  assert.equal(b.inside(vp), true);
  b.add(2, translation(10, 0, 0), [1, 1, 1]);
  assert.equal(b.inside(vp), false);
});

test("a mirroring matrix has a negative determinant", () => {
  assert.ok(determinant(new THREE.Matrix4().makeScale(1, -1, 1).toArray()) < 0);
  assert.ok(determinant(new THREE.Matrix4().makeRotationY(1).toArray()) > 0);
});
