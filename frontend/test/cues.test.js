// Cue markers (src/cues.js): a time's place on the timeline and back, landing on frames.
import { test } from "node:test";
import assert from "node:assert/strict";
import { timeOfX, xOfTime } from "../src/cues.js";

const range = { first: 0, last: 48, fps: 24 };

test("a time and its place on the timeline", () => {
  assert.equal(xOfTime(0, range, 480), 0);
  assert.equal(xOfTime(1, range, 480), 240);
  assert.equal(xOfTime(2, range, 480), 480);
  for (const t of [0, 0.5, 1.25, 2]) assert.equal(timeOfX(xOfTime(t, range, 480), range, 480), t);
});

test("a place lands on the nearest frame, within the timeline", () => {
  assert.equal(timeOfX(243, range, 480), 1);            // frame 24.3 -> 24
  assert.equal(timeOfX(-50, range, 480), 0);
  assert.equal(timeOfX(900, range, 480), 2);
  assert.equal(timeOfX(100, { first: 12, last: 12, fps: 24 }, 480), 0.5);   // a timeline of one frame
});
