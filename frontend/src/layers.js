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
//
// Given where the moving layer can change the picture (a damage.js grid of tiles), a frame copies the
// still picture only over the tiles of this frame and of the frame before, and draws the moving layer
// there: the canvas keeps its drawing buffer between frames (preserveDrawingBuffer), so elsewhere it
// already shows the frame. What the moving layer draws outside those tiles leaves the picture as it is
// (its ground is transparent where no moving shadow falls; overlays are opaque lines drawn again on
// themselves). Without a damage, or after anything else changed, the whole picture is drawn.
import * as THREE from "three";
import { fill, patchGeometry } from "./damage.js";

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
    this.patch = new THREE.Mesh(new THREE.BufferGeometry(), this.copy.material);   // the copy over some tiles
    this.patch.frustumCulled = false;
    this.patch.visible = false;
    this.copyScene = new THREE.Scene();
    this.copyScene.add(this.copy, this.patch);
    this.last = null;       // the damage of the moving layer's last frame drawn (null: not known, all)
    this.copied = 0;        // tiles the last frame copied the still picture over (-1: all of it)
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
    this.patch.geometry.dispose();
    this.patch.geometry = patchGeometry(size.x, size.y);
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

  // draw a frame; `damage` (damage.js), when given, holds every tile the moving layer can change
  render(camera, damage = null) {
    const r = this.renderer;
    camera.updateMatrixWorld();
    this.ensureTarget();
    if (this.viewChanged(camera)) this.stillDirty = true;
    if (!this.moving.children.some((o) => (o.isMesh && !o.userData.ground) || o.isLineSegments)) {   // nothing moves: draw directly
      r.setRenderTarget(null);
      r.render(this.still, camera);
      this.stillDirty = true;   // the texture was not kept up to date
      this.last = null;
      this.copied = -1;
      this.renderOverlays(camera);
      return;
    }
    const last = this.last, some = damage && !damage.whole && last && !this.stillDirty &&
      last.width === damage.width && last.height === damage.height;
    if (this.stillDirty) {
      r.setRenderTarget(this.target);
      r.render(this.still, camera);
      this.stillDirty = false;
    }
    r.setRenderTarget(null);
    const clear = r.autoClear;
    if (some) {   // the still picture over this frame's tiles and the last's
      const both = damage.copy();
      both.add(last);
      fill(this.patch.geometry, both);
      this.copy.visible = false; this.patch.visible = true;
      r.autoClear = false;
      r.render(this.copyScene, this.copyCamera);
      this.copy.visible = true; this.patch.visible = false;
      this.copied = both.count;
    } else {
      r.render(this.copyScene, this.copyCamera);
      this.copied = -1;
    }
    this.last = damage && !damage.whole ? damage : null;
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
