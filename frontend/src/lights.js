// The viewport's lights, in one place: the gl renderer's default rig (charli/render/lights.py), in camera
// coordinates, so it turns with the camera. three's Lambert divides by pi, so intensities are scaled by it.
import * as THREE from "three";

const KEY_FROM = [-0.5, 0.6, 0.6], FILL_FROM = [0.9, 0.0, 0.45];
const KEY = 0.8, FILL = 0.25, AMBIENT = 0.2;

export class Rig {
  // one copy of the rig in each scene given (the layers are drawn separately)
  constructor(scenes) {
    this.lights = [];   // [light, direction it comes from, in camera coordinates]
    for (const scene of scenes) {
      for (const [from, intensity] of [[KEY_FROM, KEY], [FILL_FROM, FILL]]) {
        const light = new THREE.DirectionalLight(0xffffff, intensity * Math.PI);
        scene.add(light, light.target);
        this.lights.push([light, new THREE.Vector3(...from)]);
      }
      scene.add(new THREE.AmbientLight(0xffffff, AMBIENT * Math.PI));
    }
  }

  // place the lights for a camera (its matrixWorld up to date)
  follow(camera) {
    for (const [light, from] of this.lights) {
      light.position.copy(from).applyMatrix4(camera.matrixWorld);
      light.target.position.copy(camera.position);
      light.updateMatrixWorld(); light.target.updateMatrixWorld();
    }
  }
}
