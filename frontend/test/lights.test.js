// Where a layer's ground can catch shadows (src/lights.js): the ground plane's rectangle outside which the
// key's shadows of a box of casters cannot fall, and the moving layer's ground confined to it.
import { test } from "node:test";
import assert from "node:assert/strict";
import * as THREE from "three";
import { Rig, shadowReach } from "../src/lights.js";

// a deterministic stream of numbers in [0, 1)
function random(seed) { let s = seed >>> 0; return () => ((s = (s * 1664525 + 1013904223) >>> 0) / 2 ** 32); }

test("every point of the casters has its shadow inside the reach, soft edge and all", () => {
  const next = random(7);
  for (let trial = 0; trial < 200; trial++) {
    const min = new THREE.Vector3(next() * 10 - 5, next() * 4, next() * 10 - 5);
    const box = new THREE.Box3(min, min.clone().add(new THREE.Vector3(next() * 3, next() * 3, next() * 3)));
    const towards = new THREE.Vector3(next() * 2 - 1, 0.1 + next(), next() * 2 - 1).normalize();
    const groundY = -next(), margin = next() * 0.5;
    const [x0, z0, x1, z1] = shadowReach(box, towards.toArray(), groundY, margin);
    for (let k = 0; k < 50; k++) {
      const p = new THREE.Vector3(box.min.x + next() * (box.max.x - box.min.x), box.min.y + next() * (box.max.y - box.min.y),
        box.min.z + next() * (box.max.z - box.min.z));
      const shadow = p.clone().addScaledVector(towards, -(p.y - groundY) / towards.y);
      // the soft edge: any ground point within `margin` of the shadow, measured across the light
      assert.ok(shadow.x - margin / towards.y >= x0 - 1e-9 && shadow.x + margin / towards.y <= x1 + 1e-9, `x ${shadow.x} in ${x0}..${x1}`);
      assert.ok(shadow.z - margin / towards.y >= z0 - 1e-9 && shadow.z + margin / towards.y <= z1 + 1e-9, `z ${shadow.z} in ${z0}..${z1}`);
    }
  }
});

test("a light straight above reaches the casters' own footprint and the margin; a grazing one anywhere", () => {
  const box = new THREE.Box3(new THREE.Vector3(1, 0, 2), new THREE.Vector3(2, 1, 4));
  assert.deepEqual(shadowReach(box, [0, 1, 0], 0, 0.25), [0.75, 1.75, 2.25, 4.25]);
  assert.equal(shadowReach(box, [1, 0.01, 0], 0, 0.25), null);
  assert.equal(shadowReach(box, [0, -1, 0], 0, 0.25), null);
});

test("the moving layer's ground is confined under what moves, and hidden when nothing moving casts", () => {
  const still = new THREE.Scene(), moving = new THREE.Scene(), rig = new Rig([still, moving]);
  const camera = new THREE.PerspectiveCamera(45, 4 / 3, 0.1, 1000);
  camera.position.set(30, 40, 60);
  camera.lookAt(0, 0, 0);
  camera.updateMatrixWorld();
  rig.fit(new THREE.Box3(new THREE.Vector3(-50, 0, -50), new THREE.Vector3(50, 1, 50)));
  rig.follow(camera);
  const [whole, confined] = rig.grounds;
  const a = whole.scale.x * whole.scale.z;
  rig.confine(1, new THREE.Box3(new THREE.Vector3(-1, 0, -1), new THREE.Vector3(1, 1, 1)));
  assert.ok(confined.visible);
  assert.ok(confined.scale.x * confined.scale.z < a / 1000, `${confined.scale.x} x ${confined.scale.z}`);
  assert.equal(whole.scale.x * whole.scale.z, a);                   // the still layer's ground stays whole
  assert.ok(Math.abs(confined.position.x) < 5 && Math.abs(confined.position.z) < 5);
  rig.confine(1, new THREE.Box3());
  assert.equal(confined.visible, false);
  // fitted again, the ground is whole until confined
  rig.fit(new THREE.Box3(new THREE.Vector3(-50, 0, -50), new THREE.Vector3(50, 1, 50)));
  assert.equal(confined.visible, true);
  assert.equal(confined.scale.x * confined.scale.z, a);
});
