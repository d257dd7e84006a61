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
