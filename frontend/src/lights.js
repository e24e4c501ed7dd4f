// The viewport's lights, shadows and shadow-catching ground: the gl renderer's default look
// (charli/render/look.py), so that what one sees while editing is what `charli render` draws.
//
// The rig is look.py's three-point lighting in camera coordinates (it turns with the camera): a warm
// key from above left that casts soft (percentage-closer filtered) shadows, a cool weak fill from the
// right, a rim from behind, and a hemisphere ambient (sky above, ground below). Intensities are in
// linear light, as look.py gives them; three's Lambert divides by pi, so they are scaled by it. The
// ground only catches shadows: a plane under the scene's lowest point, `REACH` scene sizes across,
// darkened by `DARKNESS` where the key's shadow falls (look.Ground). The shadow camera and the ground
// are fitted to the box they are given (the scene's box: the same box the default camera frames).
// A layer's ground can be confined to where the shadows of that layer's casters can fall (`confine`):
// the moving layer's ground is drawn every frame, and a software renderer pays for every pixel of it.
import * as THREE from "three";

// look.py: RigLight(towards in camera coordinates, linear colour), SKY, GROUND, Ground, Shadows
export const KEY = { towards: [-0.45, 0.8, 0.6], colour: [0.9, 0.86, 0.79] };
export const FILL = { towards: [0.95, 0.1, 0.35], colour: [0.16, 0.18, 0.23] };
export const RIM = { towards: [0.0, 0.55, -0.85], colour: [0.35, 0.35, 0.4] };
export const SKY = [0.20, 0.22, 0.26], GROUND = [0.07, 0.065, 0.06];
export const DARKNESS = 0.55, REACH = 1.2, SHADOW_SIZE = 1024;

// how far past the shadow of a point its filtered (soft) edge reaches, in shadow-map texels: the filter's
// radius and the 2x2 taps of each of its samples (three's PCF: shadowmap_pars_fragment)
const FILTER_REACH = 2;

// The rectangle of a ground plane (y = groundY) outside which the shadows of what is inside the world box
// `casters` cannot fall, for a light coming from the direction `towards` (world, normalised), as
// [x0, z0, x1, z1]; `margin` (world units, measured across the light) is added for the soft edge.
// Null when the light grazes the ground or comes from under it (the shadows reach anywhere then).
export function shadowReach(casters, towards, groundY, margin) {
  const [dx, dy, dz] = towards;
  if (!(dy > 0.05)) return null;
  let x0 = Infinity, z0 = Infinity, x1 = -Infinity, z1 = -Infinity;
  for (let k = 0; k < 8; k++) {
    const x = k & 1 ? casters.max.x : casters.min.x, y = k & 2 ? casters.max.y : casters.min.y;
    const z = k & 4 ? casters.max.z : casters.min.z, t = Math.max(y - groundY, 0) / dy;
    // a corner's shadow (along the light, down to the ground) and the corner itself above the ground
    for (const [px, pz] of [[x - dx * t, z - dz * t], [x, z]]) {
      if (px < x0) x0 = px; if (px > x1) x1 = px; if (pz < z0) z0 = pz; if (pz > z1) z1 = pz;
    }
  }
  const m = margin / dy;   // a length across the light is longer on the ground, along the light's tilt
  return [x0 - m, z0 - m, x1 + m, z1 + m];
}

function linear([r, g, b]) { return new THREE.Color().setRGB(r, g, b, THREE.LinearSRGBColorSpace); }

export class Rig {
  // one copy of the rig in each scene given (the layers are drawn separately: each layer's key casts
  // the shadows of what is in that layer, onto that layer and its own copy of the ground)
  constructor(scenes) {
    this.lights = [];   // [light, direction it comes from, in camera coordinates, casts shadows]
    this.grounds = [];
    this.box = null;
    for (const scene of scenes) {
      for (const [light, shadows] of [[KEY, true], [FILL, false], [RIM, false]]) {
        const d = new THREE.DirectionalLight(linear(light.colour), Math.PI);
        if (shadows) {
          d.castShadow = true;
          d.shadow.mapSize.set(SHADOW_SIZE, SHADOW_SIZE);
          d.shadow.bias = -0.0005;
          d.shadow.normalBias = 0.02;
          d.shadow.radius = 3;
        }
        scene.add(d, d.target);
        this.lights.push([d, new THREE.Vector3(...light.towards).normalize(), shadows]);
      }
      scene.add(new THREE.HemisphereLight(linear(SKY), linear(GROUND), Math.PI));
      const ground = new THREE.Mesh(new THREE.PlaneGeometry(1, 1).rotateX(-Math.PI / 2),
        new THREE.ShadowMaterial({ opacity: DARKNESS, depthWrite: false }));
      ground.receiveShadow = true;
      ground.visible = false;
      ground.renderOrder = -1;
      ground.userData.ground = true;   // (not a pickable instance)
      scene.add(ground);
      this.grounds.push(ground);
    }
  }

  // the box (a THREE.Box3, or null) the shadow camera and the ground are fitted to
  fit(box) {
    this.box = box && !box.isEmpty() ? box.clone() : null;
    for (const ground of this.grounds) {
      ground.visible = !!this.box;
      if (!this.box) continue;
      // shadows.ground_plane: a little under the lowest point (a floor of the scene's own wins), its
      // half side REACH x 1.5 of the box's largest side
      const centre = this.box.getCenter(new THREE.Vector3()), size = this.box.getSize(new THREE.Vector3());
      const largest = Math.max(size.x, size.y, size.z, 1e-6), span = 2 * REACH * largest * 1.5;
      ground.position.set(centre.x, this.box.min.y - 2e-3 * largest, centre.z);
      ground.scale.set(span, 1, span);
      ground.updateMatrixWorld();
      ground.userData.whole = [centre.x - span / 2, centre.z - span / 2, centre.x + span / 2, centre.z + span / 2];
    }
  }

  // where on the ground of the k-th scene the key's shadows of `casters` (a world box) can fall, after
  // `fit` and `follow`: a rectangle [x0, z0, x1, z1] of the ground plane (within the ground), null for
  // anywhere on it, or "none" (the ground is not drawn, or the shadows miss it)
  reach(k, casters) {
    const ground = this.grounds[k], [key] = this.lights[k * 3];
    if (!ground.visible || !casters || casters.isEmpty()) return "none";
    const whole = ground.userData.whole, towards = key.position.clone().sub(key.target.position).normalize();
    const c = key.shadow.camera, texel = (c.right - c.left) / key.shadow.mapSize.x;
    const margin = (key.shadow.radius + FILTER_REACH) * texel * 2 + Math.abs(key.shadow.normalBias);
    const reach = shadowReach(casters, [towards.x, towards.y, towards.z], ground.position.y, margin);
    if (!reach) return null;
    const x0 = Math.max(reach[0], whole[0]), z0 = Math.max(reach[1], whole[1]);
    const x1 = Math.min(reach[2], whole[2]), z1 = Math.min(reach[3], whole[3]);
    return x1 > x0 && z1 > z0 ? [x0, z0, x1, z1] : "none";
  }

  // the height of the k-th scene's ground
  groundY(k) { return this.grounds[k].position.y; }

  // confine the ground of the k-th scene to where the key's shadows of `casters` (a world box, or null:
  // that scene casts none) can fall, after `fit` and `follow`: outside it that ground catches no shadow,
  // so it would draw nothing there (a ShadowMaterial is transparent where lit)
  confine(k, casters) {
    const ground = this.grounds[k], reach = this.reach(k, casters);
    if (reach === null) return;   // (the whole ground)
    if (reach === "none") { ground.visible = false; return; }
    const [x0, z0, x1, z1] = reach;
    ground.position.x = (x0 + x1) / 2; ground.position.z = (z0 + z1) / 2;
    ground.scale.set(x1 - x0, 1, z1 - z0);
    ground.updateMatrixWorld();
  }

  // place the lights for a camera (its matrixWorld up to date): each comes from its direction in the
  // camera's frame; the key's shadow camera looks at the box from there, wide enough to hold it
  follow(camera) {
    const basis = new THREE.Matrix4().extractRotation(camera.matrixWorld);
    const centre = this.box ? this.box.getCenter(new THREE.Vector3()) : camera.position.clone();
    const radius = this.box ? Math.max(this.box.getSize(new THREE.Vector3()).length() / 2, 1e-4) * REACH * 1.5 : 1;
    for (const [light, towards, shadows] of this.lights) {
      const dir = towards.clone().applyMatrix4(basis);
      light.position.copy(centre).addScaledVector(dir, radius * 2);
      light.target.position.copy(centre);
      if (shadows) {
        const c = light.shadow.camera;
        c.left = -radius; c.right = radius; c.top = radius; c.bottom = -radius;
        c.near = radius * 0.01; c.far = radius * 4;
        c.updateProjectionMatrix();
        light.castShadow = !!this.box;
      }
      light.updateMatrixWorld(); light.target.updateMatrixWorld();
    }
  }
}
