// The viewer's hand-written protobuf reader and writer (client/web/src/proto.js) name every field
// they use in SCHEMA; this checks each name and number against proto/guff/v1/guff.proto, so a
// renamed or renumbered field fails here rather than decoding garbage in the browser. Then a
// round trip through the writer and the reader.   Plain Node (v18+):  node tests/js/proto_schema_test.mjs
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

import * as proto from '../../client/web/src/proto.js';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const text = readFileSync(join(root, 'proto', 'guff', 'v1', 'guff.proto'), 'utf8').replace(/\/\/.*$/gm, '');

// message name -> { field name -> number }, oneof members included.
const messages = {};
for (const m of text.matchAll(/message\s+(\w+)\s*\{/g)) {
  let depth = 1;
  let i = m.index + m[0].length;
  const start = i;
  while (depth > 0 && i < text.length) {
    if (text[i] === '{') ++depth;
    else if (text[i] === '}') --depth;
    ++i;
  }
  const body = text.slice(start, i - 1);
  const fields = {};
  for (const f of body.matchAll(/(?:repeated\s+|optional\s+)?[\w.]+\s+(\w+)\s*=\s*(\d+)\s*;/g)) fields[f[1]] = Number(f[2]);
  messages[m[1]] = fields;
}

let failures = 0;
let checked = 0;
const fail = (what) => {
  ++failures;
  console.log(`FAIL ${what}`);
};
for (const [message, fields] of Object.entries(proto.SCHEMA)) {
  const declared = messages[message];
  if (!declared) {
    fail(`${message}: not a message of guff.proto`);
    continue;
  }
  for (const [name, number] of Object.entries(fields)) {
    ++checked;
    if (declared[name] === undefined) fail(`${message}.${name}: no such field in guff.proto`);
    else if (declared[name] !== number) fail(`${message}.${name} is ${declared[name]} in guff.proto, ${number} in proto.js`);
  }
}

// Round trips: what the writer writes, the reader reads (negative int32s and 64-bit values too).
const w = new proto.Writer();
w.varint(1, 300);
w.rawVarint(5 * 8 + 0);
w.rawVarint(-1);
w.double(2, 1.5);
w.float(3, -2.25);
w.string(4, 'pätrol');
w.varint(6, 2 ** 40 + 7);
const r = new proto.Reader(w.finish());
const got = {};
r.fields((n) => {
  if (n === 1) got.a = r.uint32();
  else if (n === 5) got.neg = r.int32();
  else if (n === 2) got.d = r.double();
  else if (n === 3) got.f = r.float();
  else if (n === 4) got.s = r.string();
  else if (n === 6) got.big = r.uint64();
  else return false;
});
const want = { a: 300, neg: -1, d: 1.5, f: -2.25, s: 'pätrol', big: 2 ** 40 + 7 };
for (const k of Object.keys(want)) {
  ++checked;
  if (got[k] !== want[k]) fail(`round trip ${k}: got ${got[k]}, expected ${want[k]}`);
}
// A report that sets only the format writes it even when it is POSE_NONE (proto3 optional).
const report = proto.encodeClientReport({ format: 0 });
++checked;
if (report.length !== 2 || report[0] !== (proto.SCHEMA.ClientReport.format << 3) || report[1] !== 0)
  fail(`ClientReport{format: POSE_NONE} encodes as ${Array.from(report)}`);
// An acknowledgement (delta formats) carries only ack_tick and, when set, missing_baseline.
for (const [args, want] of [
  [{ ackTick: 300 }, [proto.SCHEMA.ClientReport.ack_tick << 3, 0xac, 0x02]],
  [{ ackTick: 300, missingBaseline: true }, [proto.SCHEMA.ClientReport.ack_tick << 3, 0xac, 0x02, proto.SCHEMA.ClientReport.missing_baseline << 3, 1]],
  [{ ackTick: 2 ** 40 + 7 }, [proto.SCHEMA.ClientReport.ack_tick << 3, 0x87, 0x80, 0x80, 0x80, 0x80, 0x20]],
]) {
  ++checked;
  const got = Array.from(proto.encodeClientReport(args));
  if (got.join() !== want.join()) fail(`ClientReport${JSON.stringify(args)} encodes as ${got}, expected ${want}`);
}
// Bandwidth budgets: max_kbps (proto3 optional: absent unless given, 0 written) and view. The
// expected bytes by hand, as protobuf writes them (fields in number order, zero floats left out;
// `protoc --encode=guff.v1.ClientReport` gives the same):
//   38 40         field 7 (max_kbps) varint: 7 << 3 | 0 = 0x38; 64 = 0x40
//   42 18         field 8 (view) length-delimited: 8 << 3 | 2 = 0x42; 24 bytes:
//     0a 0a         View.eye (1 << 3 | 2), 10 bytes: Vec3 of x = 1, z = 2 (y = 0 left out)
//       0d 00 00 80 3f    Vec3.x float (1 << 3 | 5 = 0x0d): 1.0f = 0x3f800000, little-endian
//       1d 00 00 00 40    Vec3.z float (3 << 3 | 5 = 0x1d): 2.0f = 0x40000000
//     12 05         View.forward (2 << 3 | 2), 5 bytes: Vec3 of y = 1
//       15 00 00 80 3f    Vec3.y float (2 << 3 | 5 = 0x15): 1.0f
//     1d 00 00 00 3f    View.half_angle float (3 << 3 | 5): 0.5f = 0x3f000000
// 1,000,000 (the largest budget) is 0xF4240: 7-bit groups from the low end 0x40, 0x04, 0x3d,
// each but the last with the continuation bit: c0 84 3d. A zero eye is still an eye (a message
// field: present, empty); -0 is not +0 (protobuf compares a float's bits).
for (const [args, want] of [
  [{ maxKbps: 64 }, [0x38, 0x40]],
  [{ maxKbps: 0 }, [0x38, 0x00]],
  [{ maxKbps: 1000000 }, [0x38, 0xc0, 0x84, 0x3d]],
  [{ fps: 30, maxKbps: 64 }, [0x09, 0, 0, 0, 0, 0, 0, 0x3e, 0x40, 0x38, 0x40]],
  [{ maxKbps: 64, view: { eye: { x: 1, y: 0, z: 2 }, forward: { x: 0, y: 1, z: 0 }, halfAngle: 0.5 } },
    [0x38, 0x40, 0x42, 0x18, 0x0a, 0x0a, 0x0d, 0x00, 0x00, 0x80, 0x3f, 0x1d, 0x00, 0x00, 0x00, 0x40,
     0x12, 0x05, 0x15, 0x00, 0x00, 0x80, 0x3f, 0x1d, 0x00, 0x00, 0x00, 0x3f]],
  [{ view: { eye: { x: 0, y: 0, z: 0 }, forward: { x: -0, y: 0, z: 0 }, halfAngle: 0 } },
    [0x42, 0x09, 0x0a, 0x00, 0x12, 0x05, 0x0d, 0x00, 0x00, 0x00, 0x80]],
  [{ ackTick: 5 }, [0x20, 0x05]], // no maxKbps, no view: neither written
]) {
  ++checked;
  const got = Array.from(proto.encodeClientReport(args));
  if (got.join() !== want.join()) fail(`ClientReport${JSON.stringify(args)} encodes as ${got}, expected ${want}`);
}

// A budgeted Frame, by hand: tick 7, deferred ids 3, 5, 6, 200 (gaps 3, 2, 1, 194; 194 is the
// varint c2 01), max_kbps 64, budget_kbps 61.5 (0x42760000). deferred_id_gaps packed (what guffd
// writes: 3a = 7 << 3 | 2, 5 bytes of varints), unpacked (38 = 7 << 3 | 0 before each value: a
// parser must take both), and split over a packed run and loose values (the runs concatenate).
{
  const tail = [0x40, 0x40, 0x4d, 0x00, 0x00, 0x76, 0x42]; // max_kbps (8 << 3 | 0) 64, budget_kbps (9 << 3 | 5) 61.5f
  const encodings = {
    packed: [0x08, 0x07, 0x3a, 0x05, 0x03, 0x02, 0x01, 0xc2, 0x01, ...tail],
    unpacked: [0x08, 0x07, 0x38, 0x03, 0x38, 0x02, 0x38, 0x01, 0x38, 0xc2, 0x01, ...tail],
    split: [0x08, 0x07, 0x3a, 0x02, 0x03, 0x02, ...tail, 0x38, 0x01, 0x3a, 0x02, 0xc2, 0x01],
  };
  const f = proto.newFrame();
  for (const [name, bytes] of Object.entries(encodings)) {
    proto.decodeFrame(Uint8Array.from(bytes), f);
    ++checked;
    const ids = Array.from(f.deferred.subarray(0, f.deferredCount));
    if (f.tick !== 7 || ids.join() !== '3,5,6,200' || f.maxKbps !== 64 || f.budgetKbps !== 61.5 || f.count !== 0)
      fail(`Frame with deferred_id_gaps ${name}: tick ${f.tick}, deferred [${ids}], max_kbps ${f.maxKbps}, ` +
           `budget_kbps ${f.budgetKbps}, ${f.count} characters`);
  }
  // The frame object is reused: a frame without a budget clears them, and a frame of more deferred
  // characters than the array holds grows it (uint32 sums, as guffd's ids are).
  const deferred = f.deferred;
  proto.decodeFrame(Uint8Array.of(0x08, 0x08), f);
  ++checked;
  if (f.tick !== 8 || f.deferredCount !== 0 || f.maxKbps !== 0 || f.budgetKbps !== 0 || f.deferred !== deferred)
    fail(`a Frame without a budget after one with: deferred ${f.deferredCount}, max_kbps ${f.maxKbps}, budget_kbps ${f.budgetKbps}`);
  const many = new proto.Writer();
  many.bytes(proto.SCHEMA.Frame.deferred_id_gaps, Uint8Array.from({ length: 100 }, (_, i) => (i === 0 ? 10 : 1)));
  proto.decodeFrame(many.finish(), f);
  ++checked;
  if (f.deferredCount !== 100 || f.deferred[0] !== 10 || f.deferred[99] !== 109)
    fail(`100 deferred ids decode as ${f.deferredCount}: ${f.deferred[0]} .. ${f.deferred[99]}`);
  // Characters and deferred ids together (a CharacterFrame of id 4 between the gaps' fields).
  proto.decodeFrame(Uint8Array.of(0x38, 0x03, 0x2a, 0x02, 0x08, 0x04, 0x38, 0x02, 0x40, 0x10), f);
  ++checked;
  if (f.count !== 1 || f.characters[0].id !== 4 || f.deferredCount !== 2 || f.deferred[0] !== 3 || f.deferred[1] !== 5 || f.maxKbps !== 16)
    fail(`a Frame of character 4 and deferred 3, 5: ${f.count} characters, deferred [${Array.from(f.deferred.subarray(0, f.deferredCount))}]`);
}
// Truncated messages are errors, not silent zeros.
++checked;
try {
  new proto.Reader(Uint8Array.of(0x0a, 0x05, 0x01)).fields(() => false); // a 5-byte field with 1 byte
  fail('a truncated field was read');
} catch (e) {
  if (!(e instanceof proto.ProtoError)) fail(`truncation threw ${e}`);
}
console.log(`${checked - failures} passed, ${failures} failed`);
process.exit(failures === 0 ? 0 : 1);
