// Statements to instances (src/highlight.js): an instance is highlighted when its statement is named or
// when it stands inside an instance a named reference made.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { Labels, Outline } from "../src/highlight.js";
import { Shape } from "../src/batches.js";

test("the instances of statements, directly and inside the references that made them", () => {
  // `def arm cube; sphere; end; arm (ref 10); arm (ref 11); cone (12);` as the mirror labels it
  const labels = new Labels();
  labels.context(1, 0, 10);
  labels.context(2, 0, 11);
  labels.set(100, 1, 1); labels.set(101, 2, 1);     // cube (1) and sphere (2) in the first arm
  labels.set(102, 1, 2); labels.set(103, 2, 2);     // in the second
  labels.set(104, 12, 0);                            // the cone, at the top level
  assert.deepEqual(labels.instancesOf([1]), [100, 102]);           // the cube in both arms
  assert.deepEqual(labels.instancesOf([11]), [102, 103]);          // one arm
  assert.deepEqual(labels.instancesOf([10, 11]), [100, 101, 102, 103]);   // a def line: every arm
  assert.deepEqual(labels.instancesOf([12]), [104]);
  assert.deepEqual(labels.instancesOf([]), []);
  // nested contexts: an instance deep in a recursion is inside every reference of its chain
  labels.context(3, 1, 20);
  labels.set(105, 1, 3);
  assert.deepEqual(labels.instancesOf([20]), [105]);
  assert.ok(labels.instancesOf([10]).includes(105));
});

test("10,000 instances are found from one statement id", () => {
  const labels = new Labels();
  labels.context(1, 0, 7);
  for (let k = 0; k < 10000; k++) labels.set(k, 8, 1);
  assert.equal(labels.instancesOf([8]).length, 10000);
  assert.equal(labels.instancesOf([7]).length, 10000);
});

test("outlines follow their instances and go with them", () => {
  const outline = new Outline();
  const shape = new Shape("surface", new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), new Uint32Array([0, 1, 2]), new Uint32Array(0));
  outline.add(1, 5, shape, new THREE.Matrix4().toArray());
  outline.add(2, 5, shape, new THREE.Matrix4().makeTranslation(3, 0, 0).toArray());
  assert.equal(outline.size, 2);
  assert.equal(outline.batches.size, 1);
  const batch = outline.batches.get(5);
  assert.equal(batch.material.depthTest, false);     // drawn over what hides them
  outline.move(2, new THREE.Matrix4().makeTranslation(9, 0, 0).toArray());
  assert.equal(batch.matrixOf(2)[12], 9);
  outline.remove(1);
  outline.remove(2);
  assert.equal(outline.batches.size, 0);
  assert.equal(outline.scene.children.length, 0);
});
