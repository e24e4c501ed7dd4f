// Which instances a statement made, and how the highlighted ones are drawn.
//
// Each instance comes labelled with the statement that made it and its context: the chain of references
// (instances of models) it stands in, each context sent once as (parent, reference's statement). A
// highlight names statements, so it is small whatever the number of instances; `Labels.instancesOf`
// finds the instances, those a statement made directly or inside the instances it made.
//
// Highlighted instances keep their own colour and get an outline: their edges drawn over the picture
// in HIGHLIGHT, through what hides them, so a selection never reads as an object's own colour.
import * as THREE from "three";
import { WIRE, makeBatch } from "./batches.js";

export const HIGHLIGHT = [1.0, 0.45, 0.0];

export class Labels {
  constructor() {
    this.of = new Map();        // instance id -> [statement id, context id]
    this.contexts = new Map();  // context id -> [parent context id, reference's statement id]
  }
  clear() { this.of.clear(); this.contexts.clear(); }
  set(id, statement, context) { this.of.set(id, [statement, context]); }
  delete(id) { this.of.delete(id); }
  context(id, parent, statement) { this.contexts.set(id, [parent, statement]); }

  // the instances the statements made: directly, or inside an instance a reference among them made
  instancesOf(statements) {
    const wanted = new Set(statements);
    const out = [];
    if (!wanted.size) return out;
    const inside = new Map([[0, false]]);   // context id -> whether a wanted reference is in its chain
    const within = (cid) => {
      let v = inside.get(cid);
      if (v !== undefined) return v;
      const row = this.contexts.get(cid);
      v = row ? wanted.has(row[1]) || within(row[0]) : false;
      inside.set(cid, v);
      return v;
    };
    for (const [id, [sid, cid]] of this.of) if (wanted.has(sid) || within(cid)) out.push(id);
    return out;
  }
}

// the outlines of the highlighted instances: one wire batch per geometry, in a scene drawn last
export class Outline {
  constructor() {
    this.scene = new THREE.Scene();
    this.batches = new Map();   // geometry id -> batch
    this.where = new Map();     // instance id -> geometry id
    this.changed = true;        // instances outlined or no longer (not moved) since the viewport last drew
  }
  get size() { return this.where.size; }
  has(id) { return this.where.has(id); }

  add(id, gid, shape, matrix) {
    let batch = this.batches.get(gid);
    if (!batch) {
      batch = makeBatch(this.scene, shape, WIRE, 1, THREE.DoubleSide);
      batch.material.depthTest = false;
      batch.material.depthWrite = false;
      batch.object.renderOrder = 1;
      this.batches.set(gid, batch);
    }
    batch.add(id, matrix, HIGHLIGHT);
    this.where.set(id, gid);
    this.changed = true;
  }

  remove(id) {
    const gid = this.where.get(id);
    if (gid === undefined) return;
    const batch = this.batches.get(gid);
    batch.remove(id);
    if (batch.empty) { batch.dispose(); this.batches.delete(gid); }
    this.where.delete(id);
    this.changed = true;
  }

  move(id, matrix) {
    const gid = this.where.get(id);
    if (gid !== undefined) this.batches.get(gid).setMatrix(id, matrix);
  }

  clear() {
    for (const b of this.batches.values()) b.dispose();
    this.batches.clear(); this.where.clear();
    this.changed = true;
  }

  flush() { for (const b of this.batches.values()) b.flush(); }
}
