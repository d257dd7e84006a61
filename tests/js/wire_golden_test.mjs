// Decodes every golden vector in tests/data/wire/ with client/web/src/wire.js and compares with the
// expected values bit for bit (float32 bits; "NaN" stands for any NaN); payloads marked "reject"
// must throw a WireError. Plain Node (v18+), no packages:  node tests/js/wire_golden_test.mjs
import { readdirSync, readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

import { PoseFormat, WireError, decodePose } from '../../client/web/src/wire.js';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const dir = process.argv[2] ?? join(root, 'tests', 'data', 'wire');

const bitsOf = (x) => {
  const b = new DataView(new ArrayBuffer(4));
  b.setFloat32(0, x, true);
  return b.getUint32(0, true);
};
const num = (v) => (v === 'NaN' ? NaN : v === 'Infinity' ? Infinity : v === '-Infinity' ? -Infinity : v);
const fromHex = (h) => Uint8Array.from(h.match(/../g) ?? [], (b) => parseInt(b, 16));

let failures = 0;
let checked = 0;
const fail = (name, message) => {
  ++failures;
  console.log(`FAIL ${name}: ${message}`);
};

const files = readdirSync(dir).filter((f) => f.endsWith('.json')).sort();
if (files.length === 0) {
  console.log(`no golden vectors in ${dir}`);
  process.exit(1);
}
for (const file of files) {
  const v = JSON.parse(readFileSync(join(dir, file), 'utf8'));
  const format = PoseFormat[v.pose_format];
  if (v.format !== 'guff.wire-vector.v1' || format === undefined) {
    fail(file, `unknown vector format ${v.format} / ${v.pose_format}`);
    continue;
  }
  const bind = v.bind_local ? Float32Array.from(v.bind_local.flat().map(num)) : undefined;
  const type = { joints: v.count, vertices: v.count, bindLocal: bind };
  const bytes = fromHex(v.payload_hex);
  if (v.expect === 'reject') {
    try {
      decodePose(format, bytes, type);
      fail(v.name, 'decoded a payload that must be rejected');
    } catch (e) {
      if (!(e instanceof WireError)) fail(v.name, `threw ${e} instead of a WireError`);
    }
    ++checked;
    continue;
  }
  let got;
  try {
    const out = decodePose(format, bytes, type);
    got = out.joints ?? out.vertices ?? new Float32Array(0);
  } catch (e) {
    fail(v.name, `rejected: ${e.message}`);
    continue;
  }
  const want = v.decoded.flat().map(num);
  if (got.length !== want.length) {
    fail(v.name, `${got.length} values, expected ${want.length}`);
    continue;
  }
  for (let i = 0; i < want.length; ++i) {
    const same = Number.isNaN(want[i]) ? Number.isNaN(got[i]) : bitsOf(got[i]) === bitsOf(want[i]);
    if (!same) {
      const stride = v.decoded[0].length;
      fail(v.name, `value ${i} (row ${Math.floor(i / stride)}, column ${i % stride}): got ${got[i]}, expected ${want[i]}`);
      break;
    }
  }
  ++checked;
}
console.log(`${checked} of ${files.length} golden vectors checked, ${failures} failure(s)`);
process.exit(failures === 0 ? 0 : 1);
