// Requests about places in the text (src/requests.js): sent only when the page is in step, one of a kind in
// flight, the latest of a kind waiting, a stale one asked again.
import { test } from "node:test";
import assert from "node:assert/strict";
import { Requests } from "../src/requests.js";

function setup() {
  const sent = [];
  let ready = false;
  const r = new Requests((m) => sent.push(m), () => ready);
  return { r, sent, setReady: (v) => { ready = v; r.flush(); } };
}

test("nothing goes until the page is in step; then the latest of each kind", () => {
  const { r, sent, setReady } = setup();
  r.want("drag", () => ({ type: "drag", value: 1 }));
  r.want("drag", () => ({ type: "drag", value: 2 }));
  r.want("cursor", () => ({ type: "cursor", at: 5 }));
  assert.deepEqual(sent, []);
  setReady(true);
  assert.deepEqual(sent, [{ type: "drag", value: 2 }, { type: "cursor", at: 5 }]);
});

test("one of a kind in flight: the next waits for its answer", () => {
  const { r, sent, setReady } = setup();
  setReady(true);
  r.want("pose", () => ({ n: 1 }));
  r.want("pose", () => ({ n: 2 }));
  r.want("pose", () => ({ n: 3 }));
  assert.deepEqual(sent, [{ n: 1 }]);
  assert.equal(r.inFlight("pose"), true);
  r.done("pose");
  assert.deepEqual(sent, [{ n: 1 }, { n: 3 }]);
  r.done("pose");
  assert.equal(r.inFlight("pose"), false);
});

test("a request answered as stale is asked again once in step; a dropped one is not", () => {
  const { r, sent, setReady } = setup();
  setReady(true);
  r.want("cursor", () => ({ at: 1 }));
  setReady(false);
  r.stale("cursor");
  setReady(true);
  assert.deepEqual(sent, [{ at: 1 }, { at: 1 }]);
  r.done("cursor");
  setReady(false);
  r.want("drag", () => ({ v: 9 }));
  r.drop("drag");
  setReady(true);
  assert.equal(sent.length, 2);
});
