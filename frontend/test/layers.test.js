// The two layers (src/layers.js): what stands still is drawn once into a texture and copied, what moves is
// drawn every time over it; a camera move or a change of the still layer draws it again; overlays last.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { Damage } from "../src/damage.js";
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

test("given where the moving layer can change the picture, a frame copies the still picture only there", () => {
  const { r, l, camera } = layers();
  const copies = [];
  const render = r.render.bind(r);
  r.render = (scene) => {
    if (scene.name === "copy") copies.push(l.patch.visible ? l.patch.geometry.drawRange.count / 6 : "whole");
    render(scene);
  };
  l.still.add(new THREE.Mesh(new THREE.BoxGeometry()));
  l.moving.add(new THREE.Mesh(new THREE.BoxGeometry()));
  const damage = (x, y) => { const d = new Damage(64, 48); d.rect(x, y, x, y); return d; };
  l.render(camera, damage(40, 40));                  // the first frame: the whole picture
  assert.deepEqual(copies, ["whole"]);
  r.calls = [];
  l.render(camera, damage(3, 3));                    // then this frame's tile and the last's, not cleared
  assert.deepEqual(r.calls, [["copy", "screen", false], ["moving", "screen", false]]);
  assert.deepEqual(copies, ["whole", 2]);
  assert.equal(l.copied, 2);
  l.render(camera, damage(3, 3));                    // (one tile: the same as the last's)
  assert.equal(l.copied, 1);
  l.render(camera);                                  // no damage known: the whole picture ...
  l.render(camera, damage(3, 3));                    // ... and the next frame too (the last's is not known)
  assert.deepEqual(copies.slice(3), ["whole", "whole"]);
  l.stillDirty = true;                               // the still layer changed: the whole picture
  l.render(camera, damage(3, 3));
  assert.deepEqual(copies.slice(5), ["whole"]);
  const all = damage(3, 3);
  all.all();
  l.render(camera, all);                             // what moves reaches everywhere
  assert.deepEqual(copies.slice(6), ["whole"]);
});
