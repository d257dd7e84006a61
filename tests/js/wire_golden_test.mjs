// Decodes every golden vector in tests/data/wire/ with client/web/src/wire.js and compares with the
// expected values bit for bit (float32 bits; "NaN" stands for any NaN); payloads marked "reject"
// must throw a WireError. Then the POSE_JOINTS_QUANTIZED_DELTA vectors in tests/data/wire/delta/:
// each "decode" chain decoded record by record against its baselines (codes exactly, poses bit for
// bit), each "reject" record refused with its status; and the DeltaResolver fed frames built from
// the chains (acknowledgements, missing baselines). Plain Node (v18+), no packages:
//   node tests/js/wire_golden_test.mjs [VECTOR_DIR]
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

import {
  PoseFormat, WireError, decodeHeader, decodeJointCodes, decodePose, jointCodesCheck, jointsOfCodes, newHeaderBaseline,
} from '../../client/web/src/wire.js';
import { DeltaResolver } from '../../client/web/src/delta.js';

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

// ---- POSE_JOINTS_QUANTIZED_DELTA ----------------------------------------------------------------
const deltaDir = join(dir, 'delta');
const deltaFiles = existsSync(deltaDir) ? readdirSync(deltaDir).filter((f) => f.endsWith('.json')).sort() : [];
if (deltaFiles.length === 0) fail(deltaDir, 'no delta vectors');
let deltaChecked = 0;
const codesOf = (rows) => Int32Array.from(rows.flat());
// The first difference of two float arrays by float32 bits, or '' (stride: values per row).
const firstBitDifference = (got, want, stride) => {
  if (got.length !== want.length) return `${got.length} values, expected ${want.length}`;
  for (let i = 0; i < want.length; ++i) {
    if (bitsOf(got[i]) !== bitsOf(Math.fround(want[i]))) {
      return `value ${i} (row ${Math.floor(i / stride)}, column ${i % stride}): got ${got[i]}, expected ${want[i]}`;
    }
  }
  return '';
};
const firstCodeDifference = (got, want) => {
  if (got.length !== want.length) return `${got.length / 4} joints of codes, expected ${want.length / 4}`;
  for (let i = 0; i < want.length; ++i) {
    if ((got[i] | 0) !== (want[i] | 0)) return `code ${i} (joint ${i >> 2}, word ${i & 3}): got ${got[i]}, expected ${want[i]}`;
  }
  return '';
};
const chains = [];
for (const file of deltaFiles) {
  const v = JSON.parse(readFileSync(join(deltaDir, file), 'utf8'));
  if (v.format !== 'guff.delta-vector.v1') {
    fail(file, `unknown vector format ${v.format}`);
    continue;
  }
  const step = Math.fround(v.step);
  const bind = Float32Array.from(v.bind_local.flat().map(num));
  if (v.expect === 'reject') {
    const baseline = v.baseline.length > 0 ? { codes: codesOf(v.baseline), step } : null;
    try {
      decodeJointCodes(fromHex(v.payload_hex), v.count, baseline);
      fail(v.name, `decoded a record that must be rejected (${v.status})`);
    } catch (e) {
      if (!(e instanceof WireError)) fail(v.name, `threw ${e} instead of a WireError`);
      else if (e.status !== v.status) fail(v.name, `status ${e.status} (${e.message}), expected ${v.status}`);
    }
    ++deltaChecked;
    continue;
  }
  if (v.expect !== 'decode') {
    fail(v.name, `unknown expect ${v.expect}`);
    continue;
  }
  const joints = v.bind_local.length;
  const decoded = [];
  let ok = true;
  for (let i = 0; i < v.records.length && ok; ++i) {
    const rec = v.records[i];
    const k = rec.baseline_ticks;
    const where = `${v.name} record ${i}`;
    if (k > i) {
      fail(where, `baseline_ticks ${k} before the chain's start`);
      ok = false;
      break;
    }
    const baseline = k === 0 ? null : { codes: decoded[i - k], step };
    let got;
    try {
      got = decodeJointCodes(fromHex(rec.payload_hex), joints, baseline);
    } catch (e) {
      fail(where, `rejected (${e.status}): ${e.message}`);
      ok = false;
      break;
    }
    const want = codesOf(rec.codes);
    let diff = firstCodeDifference(got.codes, want);
    if (!diff && bitsOf(got.step) !== bitsOf(step)) diff = `step ${got.step}, expected ${step}`;
    if (!diff) diff = firstBitDifference(jointsOfCodes(got.codes, got.step, bind), rec.decoded.flat().map(num), 7);
    if (diff) {
      fail(where, diff);
      ok = false;
      break;
    }
    // Decoding in place over the baseline (what a history may do) gives the same codes.
    if (baseline) {
      const inPlace = Int32Array.from(baseline.codes);
      decodeJointCodes(fromHex(rec.payload_hex), joints, { codes: inPlace, step }, inPlace);
      const d = firstCodeDifference(inPlace, want);
      if (d) fail(where, `decoded in place over its baseline: ${d}`);
    }
    // A key decodes statelessly too (decodePose); a delta there needs its baseline.
    try {
      const pose = decodePose(PoseFormat.POSE_JOINTS_QUANTIZED_DELTA, fromHex(rec.payload_hex), { joints, bindLocal: bind });
      if (k !== 0) fail(where, 'decodePose decoded a delta without its baseline');
      else {
        const d = firstBitDifference(pose.joints, rec.decoded.flat().map(num), 7);
        if (d) fail(where, `decodePose: ${d}`);
      }
    } catch (e) {
      if (k === 0 || e.status !== 'no_baseline') fail(where, `decodePose threw (${e.status}) ${e.message}`);
    }
    decoded.push(want);
  }
  if (ok) chains.push({ ...v, step, bind, joints });
  ++deltaChecked;
}
console.log(`${deltaChecked} of ${deltaFiles.length} delta vectors checked, ${failures} failure(s) so far`);

// The check: FNV-1a over 32-bit words (the step's bits, n, each joint's 4 words), halves xor-ed.
{
  const codes = Int32Array.from([268960771, -1, 0x7fffffff, -0x80000000]);
  let h = 2166136261n;
  const mix = (w) => {
    h = ((h ^ (BigInt(w) & 0xffffffffn)) * 16777619n) & 0xffffffffn;
  };
  mix(bitsOf(0.25));
  mix(1);
  for (const w of codes) mix(w);
  const want = Number((h >> 16n) ^ (h & 0xffffn));
  const got = jointCodesCheck(codes, 0.25);
  if (got !== want) fail('jointCodesCheck', `got ${got}, expected ${want} (BigInt FNV-1a)`);
}

// Beyond the vectors: `ticks` spelled in 5 bytes whose value passes 2^32 (here 2^32 + 1) is not a
// minimal varint of 1 and is above 4096; a decoder that accumulates in 32 bits would wrap it to 1.
// A 28-zero Exp-Golomb prefix is malformed. The control: the same delta with ticks as 1 byte.
{
  const step = Math.fround(0.00036621653);
  const baseline = { codes: Int32Array.from([268960771, 0, 0, 0]), step };
  const check = jointCodesCheck(baseline.codes, step);
  const record = (ticks, stream) => Uint8Array.from([2, ...ticks, check & 0xff, check >> 8, 0, ...stream]);
  const status = (bytes) => {
    try {
      decodeJointCodes(bytes, 1, baseline);
      return 'ok';
    } catch (e) {
      return e.status;
    }
  };
  const cases = [
    ['ticks 1, unchanged joint (control)', record([0x01], [0x00]), 'ok'],
    ['ticks 2^32 + 1 in 5 bytes', record([0x81, 0x80, 0x80, 0x80, 0x10], [0x00]), 'malformed'],
    ['ticks in 6 bytes', record([0x81, 0x80, 0x80, 0x80, 0x80, 0x00], [0x00]), 'malformed'],
    // changed 1, raw 0, then 28 zero bits (bits 2..29) and a one: an Exp-Golomb prefix too long.
    ['28 leading zeros', record([0x01], [0x01, 0x00, 0x00, 0x40]), 'malformed'],
  ];
  for (const [what, bytes, want] of cases) {
    const got = status(bytes);
    if (got !== want) fail(`delta extra: ${what}`, `${got}, expected ${want}`);
  }
}

// ---- the resolver -------------------------------------------------------------------------------
const walk = chains.find((c) => c.name === 'delta_walk_like');
const largest = chains.find((c) => c.name === 'delta_largest_changes_and_older_baseline');
const DELTA = PoseFormat.POSE_JOINTS_QUANTIZED_DELTA;
const character = (id, record, format = DELTA) => ({
  id, typeIndex: 0, format, pose: fromHex(record.payload_hex), position: { x: 0, y: 0, z: 0 },
});
const frameOf = (tick, characters) => ({ tick, count: characters.length, characters });
let resolverChecks = 0;
const expect = (what, cond, detail = '') => {
  ++resolverChecks;
  if (!cond) fail(`resolver: ${what}`, detail || 'not as expected');
};
const expectPose = (what, c, record) => {
  const r = c.resolved;
  expect(`${what}: resolved`, r && r.status === 'ok', r ? `status ${r.status} ${r.error?.message ?? ''}` : 'no c.resolved');
  if (r && r.status === 'ok') {
    const d = firstBitDifference(r.joints, record.decoded.flat().map(num), 7);
    expect(`${what}: pose bit for bit`, !d, d);
  }
};
if (!walk || !largest) {
  fail('resolver', 'the delta_walk_like and delta_largest_changes_and_older_baseline chains are needed');
} else {
  const types = [{ joints: walk.joints, bindLocal: walk.bind }];
  // The walk at ticks 1..4: a key, then deltas one tick back; each frame acknowledged.
  const resolver = new DeltaResolver();
  for (let i = 0; i < walk.records.length; ++i) {
    const c = character(7, walk.records[i]);
    const r = resolver.resolve(frameOf(i + 1, [c]), types);
    expect(`walk tick ${i + 1}: ackTick`, r.ackTick === i + 1, `ackTick ${r.ackTick}`);
    expect(`walk tick ${i + 1}: missing`, r.missing === false);
    expect(`walk tick ${i + 1}: counts`, r.keys === (i === 0 ? 1 : 0) && r.deltas === (i === 0 ? 0 : 1) && r.unresolved === 0 && r.malformed === 0,
      JSON.stringify(r));
    expect(`walk tick ${i + 1}: key flag`, c.resolved.key === (i === 0));
    expectPose(`walk tick ${i + 1}`, c, walk.records[i]);
  }
  // A delta whose baseline tick is not held (tick 9 was never seen): unresolved, missing, no throw.
  {
    const c = character(7, walk.records[1]);
    let r;
    try {
      r = resolver.resolve(frameOf(10, [c]), types);
    } catch (e) {
      fail('resolver: a missing baseline', `threw ${e}`);
    }
    expect('missing baseline: missing', r?.missing === true, JSON.stringify(r));
    expect('missing baseline: acknowledged anyway', r?.ackTick === 10, JSON.stringify(r));
    expect('missing baseline: counted unresolved', r?.unresolved === 1 && r?.deltas === 0, JSON.stringify(r));
    expect('missing baseline: status', c.resolved?.status === 'no_baseline', c.resolved?.status);
  }
  // A delta whose baseline tick is held with other codes (record 2 deltas against record 1; tick
  // 19 holds record 0): the check differs, unresolved.
  {
    resolver.resolve(frameOf(19, [character(7, walk.records[0])]), types);
    const c = character(7, walk.records[2]);
    const r = resolver.resolve(frameOf(20, [c]), types);
    expect('check mismatch: missing', r.missing === true && r.unresolved === 1, JSON.stringify(r));
    expect('check mismatch: status', c.resolved.status === 'baseline_mismatch', c.resolved.status);
  }
  // A delta record of tick T must not find T's own staged codes, nor a character it does not name.
  {
    const c = character(8, walk.records[1]); // id 8 was never sent
    const r = resolver.resolve(frameOf(20, [c]), types);
    expect('another character\'s baseline is not used', r.missing && c.resolved.status === 'no_baseline', JSON.stringify(r));
  }
  // reset(): a new stream holds no baselines.
  {
    resolver.reset();
    const c = character(7, walk.records[1]);
    const r = resolver.resolve(frameOf(2, [c]), types);
    expect('after reset: missing', r.missing === true && c.resolved.status === 'no_baseline', JSON.stringify(r));
  }
  // A frame without format-6 records: no acknowledgement, the history untouched.
  {
    const fresh = new DeltaResolver();
    fresh.resolve(frameOf(1, [character(7, walk.records[0])]), types);
    const other = character(7, walk.records[0], PoseFormat.POSE_JOINTS_QUANTIZED);
    const r = fresh.resolve(frameOf(2, [other]), types);
    expect('no delta records: ackTick 0', r.ackTick === 0 && !r.missing && r.keys === 0, JSON.stringify(r));
    expect('no delta records: nothing resolved', other.resolved === undefined);
    expect('no delta records: history kept', fresh.history.holds(1) && !fresh.history.holds(2));
  }
  // Two characters in each frame, one of them a delta two ticks back (the second frame was not
  // acknowledged), the other one tick back.
  {
    const both = new DeltaResolver();
    for (let i = 0; i < largest.records.length; ++i) {
      const a = character(1, walk.records[i]);
      const b = character(2, largest.records[i]);
      const r = both.resolve(frameOf(101 + i, [a, b]), types);
      expect(`two characters tick ${101 + i}`, r.ackTick === 101 + i && !r.missing && r.keys + r.deltas === 2, JSON.stringify(r));
      expectPose(`two characters tick ${101 + i}, walk`, a, walk.records[i]);
      expectPose(`two characters tick ${101 + i}, largest`, b, largest.records[i]);
    }
  }
  // The history holds 32 frames: a delta one tick back resolves against the 32nd newest, not the 33rd.
  {
    const h = new DeltaResolver(32);
    for (let t = 1; t <= 33; ++t) h.resolve(frameOf(t, [character(7, walk.records[0])]), types);
    expect('32 frames: oldest dropped', !h.history.holds(1) && h.history.holds(2) && h.history.holds(33));
    const c = character(7, walk.records[1]);
    const r = h.resolve(frameOf(3, [c]), types); // baseline tick 2, the oldest held
    expect('32 frames: the oldest held resolves', !r.missing && c.resolved.status === 'ok', JSON.stringify(r));
    const d = character(7, walk.records[1]);
    const r2 = h.resolve(frameOf(2, [d]), types); // baseline tick 1: dropped
    expect('32 frames: the dropped one is missing', r2.missing && d.resolved.status === 'no_baseline', JSON.stringify(r2));
  }
  // A malformed record and a record whose type is unknown or of another joint count.
  {
    const m = new DeltaResolver();
    const bad = { ...character(7, walk.records[0]), pose: fromHex('030100c000c0390000') };
    const wrongType = { ...character(9, walk.records[0]), typeIndex: 5 };
    const r = m.resolve(frameOf(1, [bad, wrongType]), types);
    expect('malformed: counted', r.malformed === 1 && r.keys === 1 && !r.missing && r.ackTick === 1, JSON.stringify(r));
    expect('malformed: status and error', bad.resolved.status === 'malformed' && bad.resolved.error instanceof WireError);
    expect('unknown type: count_mismatch', wrongType.resolved.status === 'count_mismatch' && wrongType.resolved.error instanceof WireError);
    // Its codes are still a baseline (as in the C++ resolver): the next delta resolves.
    const next = { ...character(9, walk.records[1]), typeIndex: 0 };
    const r2 = m.resolve(frameOf(2, [next]), types);
    expect('unknown type: codes kept as a baseline', !r2.missing && next.resolved.status === 'ok', JSON.stringify(r2));
  }
}

// ---- compact headers (tests/data/wire/header/, docs/wire-format.md "Compact header") -------------
// Each "decode" vector decoded against its baseline gives the header's bits and the rates exactly;
// each "reject" is refused with its status. Then the resolver restores a frame's fields from them.
const headerDir = join(dir, 'header');
const headerFiles = existsSync(headerDir) ? readdirSync(headerDir).filter((f) => f.endsWith('.json')).sort() : [];
if (headerFiles.length === 0) fail(headerDir, 'no header vectors');
const WIDE = ['clock', 'frame'];
const NARROW = ['x', 'y', 'z', 'heading', 'blend_weight'];
const INDEX = ['state', 'sequence', 'following', 'type', 'format'];
const headerOf = (h, rates) => {
  const b = newHeaderBaseline();
  WIDE.forEach((k, i) => { b.wide[i] = BigInt(`0x${h[`${k}_bits`]}`); });
  NARROW.forEach((k, i) => { b.narrow[i] = parseInt(h[`${k}_bits`], 16) >>> 0; });
  INDEX.forEach((k, i) => { b.index[i] = k === 'following' ? (h[k] + 1) >>> 0 : h[k] >>> 0; });
  if (rates) {
    WIDE.forEach((k, i) => { b.wideRate[i] = BigInt(rates[k]); });
    NARROW.forEach((k, i) => { b.narrowRate[i] = Number(rates[k]); });
  }
  return b;
};
const sameHeader = (a, b) =>
  [0, 1].every((i) => a.wide[i] === b.wide[i] && a.wideRate[i] === b.wideRate[i]) &&
  [0, 1, 2, 3, 4].every((i) => a.narrow[i] === b.narrow[i] && a.narrowRate[i] === b.narrowRate[i] && a.index[i] === b.index[i]);
const STATUS = { 'malformed compact header': 'malformed', 'compact header delta without its baseline': 'no_baseline' };
let headerChecked = 0;
for (const file of headerFiles) {
  const v = JSON.parse(readFileSync(join(headerDir, file), 'utf8'));
  const where = `header/${file}`;
  if (v.format !== 'guff.header-vector.v1') {
    fail(where, `format ${v.format}`);
    continue;
  }
  const base = v.baseline ? headerOf(v.baseline, v.baseline_rates) : null;
  let got = null, status = 'ok';
  try {
    got = decodeHeader(fromHex(v.payload_hex), base);
  } catch (e) {
    if (!(e instanceof WireError)) throw e;
    status = e.status;
  }
  if (v.expect === 'reject') {
    if (status !== STATUS[v.status]) fail(where, `status ${status}, expected ${STATUS[v.status]} (${v.status})`);
  } else if (status !== 'ok') {
    fail(where, `refused: ${status}`);
  } else if (!sameHeader(got, headerOf(v.header, v.rates))) {
    fail(where, 'the decoded header or rates differ');
  }
  ++headerChecked;
}
console.log(`${headerChecked} of ${headerFiles.length} header vectors checked, ${failures} failure(s) so far`);
{
  // The resolver: an absolute header, then a delta 2 ticks on against it, restore every field; a
  // delta whose frame is not held is left alone and reported.
  const read = (name) => JSON.parse(readFileSync(join(headerDir, `${name}.json`), 'utf8'));
  const walkAbs = read('absolute_walk');
  const learn = read('delta_learns_rates');
  const blank = (id, hex) => ({ id, header: fromHex(hex), typeIndex: 0, format: 0, pose: new Uint8Array(0),
    position: { x: 0, y: 0, z: 0 } });
  const resolver = new DeltaResolver();
  const a = blank(5, walkAbs.payload_hex);
  const r1 = resolver.resolve(frameOf(10, [a]), []);
  expect('header: absolute restored', r1.headers === 1 && !r1.missing && a.header.length === 0 &&
    a.format === walkAbs.header.format && a.stateIndex === walkAbs.header.state && a.followingIndex === -1 &&
    a.clock === walkAbs.header.clock && a.position.x === walkAbs.header.x && a.heading === walkAbs.header.heading,
  JSON.stringify(a));
  const b = blank(5, learn.payload_hex);
  const r2 = resolver.resolve(frameOf(12, [b]), []);
  expect('header: delta restored', r2.headers === 1 && !r2.missing && b.clock === learn.header.clock &&
    b.frame === learn.header.frame && b.position.x === learn.header.x && b.position.y === learn.header.y, JSON.stringify(b));
  const c = blank(5, learn.payload_hex);
  const r3 = resolver.resolve(frameOf(40, [c]), []); // 2 ticks back is 38: never seen
  expect('header: lost baseline reported', r3.unresolvedHeaders === 1 && r3.missing && c.header.length > 0 && c.format === 0,
    JSON.stringify(r3));
}
console.log(`${resolverChecks} resolver checks, ${failures} failure(s) in all`);
process.exit(failures === 0 ? 0 : 1);
