// The two layers (src/layers.js): what stands still is drawn once into a texture and copied, what moves is
// drawn every time over it; a camera move or a change of the still layer draws it again; overlays last.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { Layers } from "../src/layers.js";

// a renderer that records what it is asked to draw, and where
class Recorder {
  constructor() { this.calls = []; this.target = null; this.autoClear = true; }
  getDrawingBufferSize(v) { return v.set(64, 48); }
  setRenderTarget(t) { this.target = t; }
  render(scene) { this.calls.push([scene.name, this.target ? "texture" : "screen", this.autoClear]); }
}

function layers() {
  const r = new Recorder(), overlay = new THREE.Scene();
  overlay.name = "overlay";
  const l = new Layers(r, 0xffffff, [overlay]);
  l.still.name = "still"; l.moving.name = "moving"; l.copyScene.name = "copy";
  const camera = new THREE.PerspectiveCamera(45, 4 / 3, 0.1, 100);
  camera.position.set(0, 0, 5);
  return { r, l, camera, overlay };
}

test("with nothing moving the still layer is drawn straight to the screen", () => {
  const { r, l, camera } = layers();
  l.still.add(new THREE.Mesh(new THREE.BoxGeometry()));
  l.render(camera);
  assert.deepEqual(r.calls, [["still", "screen", true]]);
});

test("with something moving the still layer is drawn once, then copied under what moves", () => {
  const { r, l, camera } = layers();
  l.still.add(new THREE.Mesh(new THREE.BoxGeometry()));
  l.moving.add(new THREE.Mesh(new THREE.BoxGeometry()));
  l.render(camera);
  assert.deepEqual(r.calls, [["still", "texture", true], ["copy", "screen", true], ["moving", "screen", false]]);
  r.calls = [];
  l.render(camera);                                  // the next frame: the still picture is reused
  assert.deepEqual(r.calls, [["copy", "screen", true], ["moving", "screen", false]]);
  r.calls = [];
  l.stillDirty = true;                               // an instance added to the still layer
  l.render(camera);
  assert.equal(r.calls[0][0], "still");
  r.calls = [];
  camera.position.x = 1;                             // the camera moved
  camera.updateMatrixWorld();
  l.render(camera);
  assert.equal(r.calls[0][0], "still");
});

test("overlays are drawn last, over both, when they hold something", () => {
  const { r, l, camera, overlay } = layers();
  l.still.add(new THREE.Mesh(new THREE.BoxGeometry()));
  l.render(camera);
  assert.deepEqual(r.calls.map((c) => c[0]), ["still"]);
  overlay.add(new THREE.LineSegments(new THREE.BufferGeometry()));
  r.calls = [];
  l.render(camera);
  assert.deepEqual(r.calls, [["still", "screen", true], ["overlay", "screen", false]]);
});

test("a camera that did not move is seen as such", () => {
  const { l, camera } = layers();
  camera.updateMatrixWorld();
  assert.equal(l.viewChanged(camera), true);
  assert.equal(l.viewChanged(camera), false);
  camera.fov = 30;
  camera.updateProjectionMatrix();
  assert.equal(l.viewChanged(camera), true);
});
