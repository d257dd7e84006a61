// The viewer's joint math (client/web/src/skeleton.js) against plain 4×4 matrix products: random
// parent-relative joints on a random skeleton, model = parent's model × local, and the palette
// model × inverse bind.   Plain Node (v18+):  node tests/js/viewer_math_test.mjs
import { localToModel, palette } from '../../client/web/src/skeleton.js';

let seed = 12345;
const random = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648) * 2 - 1;

// Column-major 4×4 of a transform (tx ty tz qx qy qz qw).
function matrixOf(t, o = 0) {
  const [x, y, z, w] = [t[o + 3], t[o + 4], t[o + 5], t[o + 6]];
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
    2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
    2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0,
    t[o], t[o + 1], t[o + 2], 1,
  ];
}
function multiply(a, b) {
  const out = new Array(16).fill(0);
  for (let c = 0; c < 4; ++c) for (let r = 0; r < 4; ++r) for (let k = 0; k < 4; ++k) out[4 * c + r] += a[4 * k + r] * b[4 * c + k];
  return out;
}

const joints = 40;
const parents = [-1];
for (let j = 1; j < joints; ++j) parents.push(Math.floor(((random() + 1) / 2) * j));
const local = new Float32Array(7 * joints);
for (let j = 0; j < joints; ++j) {
  const q = [random(), random(), random(), random()];
  const n = Math.hypot(...q);
  local.set([20 * random(), 20 * random(), 20 * random(), q[0] / n, q[1] / n, q[2] / n, q[3] / n], 7 * j);
}
const model = new Float32Array(7 * joints);
localToModel(local, parents, model);
const inverseBind = new Float32Array(16 * joints);
for (let j = 0; j < joints; ++j) inverseBind.set(multiply(matrixOf(local, 7 * ((j + 3) % joints)), matrixOf(local, 7 * j)), 16 * j);
const out = new Float32Array(16 * joints);
palette(model, inverseBind, joints, out);

let failed = 0;
let worstModel = 0;
let worstPalette = 0;
const expected = [];
for (let j = 0; j < joints; ++j) {
  const m = parents[j] < 0 ? matrixOf(local, 7 * j) : multiply(expected[parents[j]], matrixOf(local, 7 * j));
  expected.push(m);
  const got = matrixOf(model, 7 * j);
  for (let i = 0; i < 16; ++i) worstModel = Math.max(worstModel, Math.abs(got[i] - m[i]));
  const p = multiply(m, Array.from(inverseBind.subarray(16 * j, 16 * j + 16)));
  for (let i = 0; i < 16; ++i) worstPalette = Math.max(worstPalette, Math.abs(out[16 * j + i] - p[i]));
}
// float32 storage over chains of up to 40 joints with 20-unit offsets
if (!(worstModel < 2e-3)) ++failed, console.log(`FAIL local -> model differs by ${worstModel}`);
if (!(worstPalette < 2e-3)) ++failed, console.log(`FAIL palette differs by ${worstPalette}`);
// A control: a wrong parent order must be seen.
const wrong = new Float32Array(7 * joints);
localToModel(local, parents.map((p) => (p < 0 ? -1 : 0)), wrong);
let moved = 0;
for (let i = 0; i < wrong.length; ++i) moved = Math.max(moved, Math.abs(wrong[i] - model[i]));
if (!(moved > 1)) ++failed, console.log('FAIL the control (other parents) gives the same model');
console.log(`local -> model within ${worstModel.toExponential(2)}, palette within ${worstPalette.toExponential(2)}`);
console.log(`${3 - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
