// Two layers of the picture: what stands still and what moves.
//
// Playing an animation, most of a scene usually stands still (the W2 field: 9,900 of 10,000 cubes).
// Drawing it again every frame is what a software renderer (headless Chromium's SwiftShader) cannot
// afford, so the still layer is drawn once into a texture with its depth (anti-aliased), and each frame
// only copies that picture and its depth to the screen and draws the moving layer over it, tested
// against the still depth. An instance joins the moving layer the first time it moves or changes
// colour, and stays there. The still layer is drawn again when it changes (an instance added or
// removed) and whenever the camera or the picture's size changes. Overlays (the outlines of highlighted
// instances, the posing gizmo) are drawn last, over both.
import * as THREE from "three";

const COPY_VERTEX = `
varying vec2 vUv;
void main() { vUv = uv; gl_Position = vec4(position.xy, 0.0, 1.0); }`;
const COPY_FRAGMENT = `
uniform sampler2D colour;
uniform sampler2D depth;
varying vec2 vUv;
void main() {
  gl_FragColor = texture2D(colour, vUv);
  gl_FragDepth = texture2D(depth, vUv).r;
  #include <colorspace_fragment>
}`;   // (the still layer is drawn in linear light into its texture; the screen is sRGB)

export class Layers {
  constructor(renderer, background, overlays = []) {
    this.renderer = renderer;
    this.overlays = overlays;
    this.still = new THREE.Scene();
    this.moving = new THREE.Scene();
    this.still.background = new THREE.Color(background);
    this.stillDirty = true;
    this.target = null;
    this.copy = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), new THREE.ShaderMaterial({
      vertexShader: COPY_VERTEX, fragmentShader: COPY_FRAGMENT, depthTest: true, depthWrite: true,
      depthFunc: THREE.AlwaysDepth, uniforms: { colour: { value: null }, depth: { value: null } },
    }));
    this.copy.frustumCulled = false;
    this.copyScene = new THREE.Scene();
    this.copyScene.add(this.copy);
    this.copyCamera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.lastView = new Float32Array(32);
  }

  scene(moving) { return moving ? this.moving : this.still; }

  ensureTarget() {
    const size = this.renderer.getDrawingBufferSize(new THREE.Vector2());
    if (this.target && this.target.width === size.x && this.target.height === size.y) return;
    this.target?.dispose();
    const depthTexture = new THREE.DepthTexture(size.x, size.y);
    depthTexture.type = THREE.UnsignedIntType;
    this.target = new THREE.WebGLRenderTarget(size.x, size.y, { samples: 4, depthTexture, depthBuffer: true });
    this.copy.material.uniforms.colour.value = this.target.texture;
    this.copy.material.uniforms.depth.value = depthTexture;
    this.stillDirty = true;
  }

  // the camera moved (or its projection changed) since the still layer was drawn
  viewChanged(camera) {
    const v = this.lastView;
    const a = camera.matrixWorldInverse.elements, b = camera.projectionMatrix.elements;
    let changed = false;
    for (let k = 0; k < 16; k++) {
      if (v[k] !== Math.fround(a[k]) || v[16 + k] !== Math.fround(b[k])) { changed = true; v[k] = a[k]; v[16 + k] = b[k]; }
    }
    return changed;
  }

  render(camera) {
    const r = this.renderer;
    camera.updateMatrixWorld();
    this.ensureTarget();
    if (this.viewChanged(camera)) this.stillDirty = true;
    if (!this.moving.children.some((o) => (o.isMesh && !o.userData.ground) || o.isLineSegments)) {   // nothing moves: draw directly
      r.setRenderTarget(null);
      r.render(this.still, camera);
      this.stillDirty = true;   // the texture was not kept up to date
      this.renderOverlays(camera);
      return;
    }
    if (this.stillDirty) {
      r.setRenderTarget(this.target);
      r.render(this.still, camera);
      this.stillDirty = false;
    }
    r.setRenderTarget(null);
    r.render(this.copyScene, this.copyCamera);
    const clear = r.autoClear;
    r.autoClear = false;
    r.render(this.moving, camera);
    r.autoClear = clear;
    this.renderOverlays(camera);
  }

  renderOverlays(camera) {
    const r = this.renderer, clear = r.autoClear;
    r.autoClear = false;
    for (const scene of this.overlays) if (scene.children.length) r.render(scene, camera);
    r.autoClear = clear;
  }

  dispose() { this.target?.dispose(); }
}
