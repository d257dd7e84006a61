// Decoders of guff.v1.CharacterFrame.pose, every PoseFormat (docs/wire-format.md is the
// specification). An ES module without dependencies for browsers and Node alike: only
// Uint8Array, DataView and Math. Every float32 operation is done in double and rounded with
// Math.fround, which gives exactly the float32 result for + - * / and sqrt, so the values are
// bit-for-bit those of the C++ decoders (tests/js/wire_golden_test.mjs checks the golden vectors).
//
// Each decoder takes the pose bytes (a Uint8Array) and the count the character type gives
// (ListTypes: joint_names.length or num_vertices), and returns a Float32Array, or throws a
// WireError when the bytes do not match the format (never reads out of bounds).
// POSE_JOINTS_QUANTIZED_DELTA records may depend on earlier frames: decodeJointCodes decodes one
// against a given baseline, DeltaResolver does a stream's frames and says what to acknowledge.

const f = Math.fround;

export const PoseFormat = Object.freeze({
  POSE_NONE: 0,
  POSE_LOCAL_F32: 1,
  POSE_MODEL_F32: 2,
  POSE_JOINTS_QUANTIZED: 3,
  POSE_VERTICES_F32: 4,
  POSE_VERTICES_Q16: 5,
  POSE_JOINTS_QUANTIZED_DELTA: 6,
  POSE_STATE: 7, // the animation state: needs the type's clips and a local sampler (C++ SDK); not decoded here
});

// status: what went wrong, as the C++ decoders' statuses name it: 'malformed' (not the format),
// and for POSE_JOINTS_QUANTIZED_DELTA also 'no_baseline' (a delta and no baseline given),
// 'baseline_mismatch' (a delta whose check is not the baseline's) and 'count_mismatch' (the
// record's or the baseline's joint count is not the type's).
export class WireError extends Error {
  constructor(message, status = 'malformed') {
    super(message);
    this.name = 'WireError';
    this.status = status;
  }
}

const INV_SQRT2 = f(Math.SQRT1_2);  // float(1/sqrt2) = 0.70710677
const ROTATION_BITS = 9;
const ROTATION_MAX = 511;

function view(bytes) {
  return new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
}

// lo + (hi - lo) * q / steps in float32, one rounding per operation, in this order.
function gridValue(q, lo, hi, steps) {
  return f(lo + f(f(f(hi - lo) * q) / steps));
}

// The smallest-three rotation of `largest` (0..3, the dropped component) and the three kept codes
// in index order (docs/wire-format.md "Rotation grid"), written as qx qy qz qw at out[at..at+3]:
// the kept components on the grid, the dropped one rebuilt >= 0, then all four divided by the
// length. C++ rotation_of_codes (core/wire/src/smallest_three.h), operation for operation.
const rotationScratch = [0, 0, 0, 0];
function rotationOfCodes(largest, q0, q1, q2, out, at) {
  const c = rotationScratch;
  let sum = 0;
  for (let i = 0, k = 0; i < 4; ++i) {
    if (i === largest) continue;
    c[i] = gridValue(k === 0 ? q0 : k === 1 ? q1 : q2, -INV_SQRT2, INV_SQRT2, ROTATION_MAX);
    ++k;
    sum = f(sum + f(c[i] * c[i]));
  }
  c[largest] = f(Math.sqrt(Math.max(0, f(1 - sum))));
  const len = f(Math.sqrt(f(f(f(f(c[0] * c[0]) + f(c[1] * c[1])) + f(c[2] * c[2])) + f(c[3] * c[3]))));
  for (let i = 0; i < 4; ++i) out[at + i] = f(c[i] / len);
}

// `items` little-endian runs of `perItem` float32, the whole payload; the error names the pose's
// items ("float32 joint pose of 30 bytes for 1 joints (28 bytes each)").
function decodeFloat32s(bytes, items, perItem, item, itemPlural) {
  if (bytes.length !== items * perItem * 4) {
    const each = `(${perItem * 4} bytes each)`;
    throw new WireError(`float32 ${item} pose of ${bytes.length} bytes for ${items} ${itemPlural} ${each}`);
  }
  const v = view(bytes);
  const out = new Float32Array(items * perItem);
  for (let i = 0; i < out.length; ++i) out[i] = v.getFloat32(4 * i, true);
  return out;
}

// POSE_LOCAL_F32 / POSE_MODEL_F32: 7 float32 per joint, tx ty tz qx qy qz qw.
export function decodeJointsF32(bytes, joints) {
  return decodeFloat32s(bytes, joints, 7, 'joint', 'joints');
}

// POSE_JOINTS_QUANTIZED. bindLocal: 7 floats per joint (ListTypes bind_local), used for the
// translations the payload does not send. Output: 7 floats per joint, tx ty tz qx qy qz qw; the
// rebuilt (dropped) component is >= 0, so a rotation may come back as -q of what the server had.
export function decodeJointsQuantized(bytes, joints, bindLocal) {
  if (bytes.length < 6) throw new WireError(`quantized pose of ${bytes.length} bytes: shorter than its 6-byte header`);
  const v = view(bytes);
  const n = v.getUint16(0, true);
  if (n !== joints) throw new WireError(`quantized pose holds ${n} joints, the type has ${joints}`);
  const range = v.getFloat32(2, true);
  if (!Number.isFinite(range) || range < 0) throw new WireError(`quantized pose with translation range ${range}`);
  const r = range > 0 ? range : 1;
  // LSB-first bit stream from byte 6 on: the next bit is bit (pos & 7) of byte 6 + (pos >> 3).
  let pos = 0;
  const totalBits = (bytes.length - 6) * 8;
  const bits = (count) => {
    if (pos + count > totalBits) throw new WireError(`quantized pose truncated at bit ${pos} of ${totalBits}`);
    let value = 0;
    for (let k = 0; k < count; ++k, ++pos) value |= ((bytes[6 + (pos >> 3)] >> (pos & 7)) & 1) << k;
    return value >>> 0;
  };
  const out = new Float32Array(joints * 7);
  for (let j = 0; j < joints; ++j) {
    const sent = bits(1);
    const largest = bits(2);
    const q0 = bits(ROTATION_BITS);
    const q1 = bits(ROTATION_BITS);
    const q2 = bits(ROTATION_BITS);
    rotationOfCodes(largest, q0, q1, q2, out, 7 * j + 3);
    for (let k = 0; k < 3; ++k) {
      if (sent) {
        out[7 * j + k] = gridValue(bits(16), -r, r, 65535);
      } else {
        if (!bindLocal || bindLocal.length < 7 * (j + 1)) {
          throw new WireError(`joint ${j} is not sent and the type has no bind pose for it`);
        }
        out[7 * j + k] = bindLocal[7 * j + k];
      }
    }
  }
  // Only the last byte's padding may remain.
  if (((pos + 7) >> 3) !== bytes.length - 6) {
    throw new WireError(`quantized pose has ${bytes.length - 6 - ((pos + 7) >> 3)} bytes after its bit stream`);
  }
  return out;
}

// POSE_VERTICES_F32: 3 float32 per vertex.
export function decodeVerticesF32(bytes, vertices) {
  return decodeFloat32s(bytes, vertices, 3, 'vertex', 'vertices');
}

// POSE_VERTICES_Q16: float32 min xyz, max xyz, then 3 uint16 per vertex.
export function decodeVerticesQ16(bytes, vertices) {
  if (bytes.length !== 24 + vertices * 6) {
    throw new WireError(`16-bit vertex pose of ${bytes.length} bytes for ${vertices} vertices (24 + 6 each)`);
  }
  const v = view(bytes);
  const lo = [0, 1, 2].map((c) => v.getFloat32(4 * c, true));
  const hi = [0, 1, 2].map((c) => v.getFloat32(12 + 4 * c, true));
  if (!lo.every(Number.isFinite) || !hi.every(Number.isFinite)) throw new WireError('16-bit vertex pose with a non-finite box');
  const out = new Float32Array(vertices * 3);
  for (let i = 0; i < out.length; ++i) {
    const c = i % 3;
    out[i] = hi[c] > lo[c] ? gridValue(v.getUint16(24 + 2 * i, true), lo[c], hi[c], 65535) : lo[c];
  }
  return out;
}

// ---- POSE_JOINTS_QUANTIZED_DELTA --------------------------------------------------------------
// docs/wire-format.md "POSE_JOINTS_QUANTIZED_DELTA"; C++ core/wire/src/joints_delta_codec.cpp. A
// record is a key (against a fixed reference) or a delta against the same character's record of
// an earlier frame. Records decode to *codes*: an Int32Array of 4 per joint, [rotation word, k0,
// k1, k2], the rotation word as in C++ JointCode (bits 0-1 largest, bits 2-28 the three kept
// 9-bit codes, the first at bit 2, bit 29 sent; always < 2^30, so non-negative), k the
// translation codes (value f32(k) * step) when sent, else 0. The golden vectors' "codes" are
// exactly these four numbers per joint.

export const JOINTS_KEY = 1;
export const JOINTS_DELTA = 2;
export const MAX_JOINTS_DELTA_TICKS = 4096;
export const JOINT_SENT_BIT = 1 << 29;
export const MAX_TRANSLATION_CODE = (1 << 24) - 1;
const MAX_ROTATION_ORDER = 9;
const RAW_ROTATION_BITS = 29;
const FLT_MIN = 2 ** -126;
// The key's reference joint: largest 3 (w), codes 256 256 256, not sent, translation codes 0.
const KEY_REFERENCE = (3 | (256 << 2) | (256 << 11) | (256 << 20)) >>> 0; // 268960771

const f32Bits = new Float32Array(1);
const u32OfF32 = new Uint32Array(f32Bits.buffer);

// A record's header: { delta, ticks, check, joints, step, size } (size: the header's bytes, before
// the orders byte; joints and step for a key only), or null when it is malformed (an unknown kind,
// truncated, ticks 0, above 4096 or not a minimal varint, a step that is not a normal positive
// float). C++ read_joints_record_header, except for a 5-byte ticks whose value passes 32 bits (e.g.
// 81 80 80 80 10, 2^32 + 1): rejected here (above 4096), where the C++ accumulates in 32 bits and
// reads 1.
export function readJointsRecordHeader(bytes, out = {}) {
  if (bytes.length === 0) return null;
  const kind = bytes[0];
  if (kind === JOINTS_KEY) {
    if (bytes.length < 8) return null;
    u32OfF32[0] = (bytes[3] | (bytes[4] << 8) | (bytes[5] << 16) | (bytes[6] << 24)) >>> 0;
    const step = f32Bits[0];
    if (!(step >= FLT_MIN) || step === Infinity) return null; // NaN, <= 0, subnormal, infinite
    out.delta = false;
    out.ticks = 0;
    out.check = 0;
    out.joints = bytes[1] | (bytes[2] << 8);
    out.step = step;
    out.size = 7;
    return out;
  }
  if (kind !== JOINTS_DELTA) return null;
  let ticks = 0;
  let i = 1;
  for (let shift = 0; ; shift += 7) {
    if (i >= bytes.length || shift > 28) return null;
    const b = bytes[i++];
    ticks += (b & 0x7f) * 2 ** shift; // a double: no wrap-around
    if (!(b & 0x80)) {
      if (b === 0 && shift > 0) return null; // not minimal
      break;
    }
  }
  if (ticks === 0 || ticks > MAX_JOINTS_DELTA_TICKS || bytes.length < i + 2) return null;
  out.delta = true;
  out.ticks = ticks;
  out.check = bytes[i] | (bytes[i + 1] << 8);
  out.joints = 0;
  out.step = 0;
  out.size = i + 2;
  return out;
}

// The 16-bit check of `joints` joints' codes with `step` (FNV-1a over 32-bit words: the step's
// float32 bits, the joint count, then per joint the rotation word and k0 k1 k2 as two's
// complement; the hash's halves xor-ed). C++ joint_codes_check.
export function jointCodesCheck(codes, step, joints = codes.length >> 2) {
  let h = 2166136261 | 0;
  f32Bits[0] = step;
  h = Math.imul(h ^ u32OfF32[0], 16777619);
  h = Math.imul(h ^ joints, 16777619);
  for (let i = 0, n = 4 * joints; i < n; ++i) h = Math.imul(h ^ codes[i], 16777619);
  h >>>= 0;
  return ((h >>> 16) ^ (h & 0xffff)) >>> 0;
}

const headerScratch = {};

// Decodes a record into codes. joints: the type's joint count (the receiver's n). baseline: for a
// delta, the codes and step of the character's record in the frame `ticks` before this one,
// { codes: Int32Array (4 per joint), step }; null or undefined: none held (a delta then throws
// 'no_baseline'). out: an optional Int32Array of at least 4 × joints to write into (it may be
// baseline.codes). Returns { codes, step } (codes: `out` when given), or throws a WireError whose
// status is 'malformed', 'no_baseline', 'baseline_mismatch' or 'count_mismatch', in C++
// decode_joint_codes' order (the header, then the baseline and count, then the bit stream).
export function decodeJointCodes(bytes, joints, baseline, out) {
  const h = readJointsRecordHeader(bytes, headerScratch);
  if (h === null || bytes.length < h.size + 1) throw new WireError(`delta joints record with a malformed header`);
  let step;
  let base = null;
  if (h.delta) {
    if (!baseline || !baseline.codes || baseline.codes.length === 0) {
      throw new WireError(`delta joints record ${h.ticks} ticks back, and no baseline held`, 'no_baseline');
    }
    if (baseline.codes.length !== 4 * joints) {
      throw new WireError(`delta's baseline has ${baseline.codes.length / 4} joints, the type ${joints}`, 'count_mismatch');
    }
    step = f(baseline.step);
    if (jointCodesCheck(baseline.codes, step, joints) !== h.check) {
      throw new WireError(`delta joints record against a different baseline (check ${h.check})`, 'baseline_mismatch');
    }
    base = baseline.codes;
  } else {
    if (h.joints !== joints) throw new WireError(`joints key holds ${h.joints} joints, the type has ${joints}`, 'count_mismatch');
    step = h.step;
  }
  const orders = bytes[h.size];
  const kr = orders & 15;
  const kt = orders >> 4;
  if (kr > MAX_ROTATION_ORDER) throw new WireError(`joints record with rotation order ${kr}`);
  const codes = out ?? new Int32Array(4 * joints);
  if (codes.length < 4 * joints) throw new RangeError(`codes array of ${codes.length} for ${joints} joints`);

  // LSB-first bit stream after the orders byte: bit b is bit (b & 7) of byte start + (b >> 3).
  const start = h.size + 1;
  const total = (bytes.length - start) * 8;
  let pos = 0;
  const truncated = () => new WireError(`joints record truncated at bit ${pos} of ${total}`);
  const bits = (count) => {
    if (pos + count > total) throw truncated();
    let value = 0;
    for (let k = 0; k < count; ++k, ++pos) value |= ((bytes[start + (pos >> 3)] >> (pos & 7)) & 1) << k;
    return value >>> 0;
  };
  // Exp-Golomb of order k (at most 27 leading zeros), then zigzag-decoded: a signed residual.
  // Values reach 2^43: plain arithmetic, no 32-bit operators.
  const residual = (k) => {
    let z = 0;
    for (;;) {
      if (pos >= total) throw truncated();
      if ((bytes[start + (pos >> 3)] >> (pos & 7)) & 1) break;
      ++pos;
      if (++z > 27) throw new WireError(`joints record: an Exp-Golomb code with more than 27 leading zeros`);
    }
    ++pos; // the one
    const low = z > 0 ? bits(z) : 0;
    const rest = k > 0 ? bits(k) : 0;
    const v = (2 ** z + low - 1) * 2 ** k + rest;
    return v % 2 === 1 ? -(v - 1) / 2 - 1 : v / 2;
  };

  for (let j = 0; j < joints; ++j) {
    // The reference, read before codes[4j..] is written (out may be the baseline).
    let rRot = KEY_REFERENCE;
    let r0 = 0;
    let r1 = 0;
    let r2 = 0;
    if (base !== null) {
      rRot = base[4 * j] >>> 0;
      r0 = base[4 * j + 1];
      r1 = base[4 * j + 2];
      r2 = base[4 * j + 3];
    }
    if (!bits(1)) { // unchanged: the reference's codes
      codes[4 * j] = rRot;
      codes[4 * j + 1] = r0;
      codes[4 * j + 2] = r1;
      codes[4 * j + 3] = r2;
      continue;
    }
    let rotation;
    if (bits(1)) { // raw: largest and the three codes
      rotation = bits(RAW_ROTATION_BITS);
    } else {
      rotation = rRot & 3;
      for (let i = 0; i < 3; ++i) {
        const shift = 2 + i * ROTATION_BITS;
        const q = ((rRot >>> shift) & ROTATION_MAX) + residual(kr);
        if (q < 0 || q > ROTATION_MAX) throw new WireError(`joints record: joint ${j}'s rotation code ${q} leaves [0, 511]`);
        rotation |= q << shift;
      }
    }
    const sent = bits(1);
    codes[4 * j] = (rotation | (sent ? JOINT_SENT_BIT : 0)) >>> 0;
    if (sent) {
      for (let i = 1; i <= 3; ++i) {
        const t = (i === 1 ? r0 : i === 2 ? r1 : r2) + residual(kt);
        if (t < -MAX_TRANSLATION_CODE || t > MAX_TRANSLATION_CODE) {
          throw new WireError(`joints record: joint ${j}'s translation code ${t} leaves ±(2^24 - 1)`);
        }
        codes[4 * j + i] = t;
      }
    } else {
      codes[4 * j + 1] = codes[4 * j + 2] = codes[4 * j + 3] = 0;
    }
  }
  // Only the last byte's padding may remain, and it must be zero.
  const used = (pos + 7) >> 3;
  if (used !== bytes.length - start) {
    throw new WireError(`joints record has ${bytes.length - start - used} bytes after its bit stream`);
  }
  if ((pos & 7) !== 0 && bytes[start + (pos >> 3)] >> (pos & 7) !== 0) throw new WireError('joints record: a padding bit is set');
  return { codes, step };
}

// The pose of codes: 7 floats per joint (tx ty tz qx qy qz qw), the rotation exactly as
// POSE_JOINTS_QUANTIZED decodes it, a sent translation f32(f32(k) · step), an unsent one the bind
// pose's (bindLocal: 7 floats per joint). C++ joints_of_codes. out: an optional Float32Array of
// at least 7 × joints. Throws a WireError ('malformed') for an unsent joint without a bind pose.
export function jointsOfCodes(codes, step, bindLocal, joints = codes.length >> 2, out = new Float32Array(7 * joints)) {
  const s = f(step);
  for (let j = 0; j < joints; ++j) {
    const rot = codes[4 * j] >>> 0;
    rotationOfCodes(rot & 3, (rot >>> 2) & ROTATION_MAX, (rot >>> 11) & ROTATION_MAX, (rot >>> 20) & ROTATION_MAX, out, 7 * j + 3);
    if (rot & JOINT_SENT_BIT) {
      for (let k = 0; k < 3; ++k) out[7 * j + k] = f(f(codes[4 * j + 1 + k]) * s);
    } else {
      if (!bindLocal || bindLocal.length < 7 * (j + 1)) throw new WireError(`joint ${j} is not sent and the type has no bind pose for it`);
      for (let k = 0; k < 3; ++k) out[7 * j + k] = bindLocal[7 * j + k];
    }
  }
  return out;
}

// POSE_JOINTS_QUANTIZED_DELTA without a history: a key to the pose; a delta throws 'no_baseline'
// (use a DeltaResolver). C++ decode_joints_key.
export function decodeJointsDeltaKey(bytes, joints, bindLocal) {
  const { codes, step } = decodeJointCodes(bytes, joints, null);
  return jointsOfCodes(codes, step, bindLocal, joints);
}

// Any format. type: { joints, vertices, bindLocal } from ListTypes (joint_names.length,
// num_vertices, bind_local). Returns { joints: Float32Array } (7 per joint), { vertices:
// Float32Array } (3 per vertex) or {} for POSE_NONE.
export function decodePose(format, bytes, type) {
  switch (format) {
    case PoseFormat.POSE_NONE:
      if (bytes.length !== 0) throw new WireError(`${bytes.length}-byte pose with format POSE_NONE`);
      return {};
    case PoseFormat.POSE_LOCAL_F32:
    case PoseFormat.POSE_MODEL_F32:
      return { joints: decodeJointsF32(bytes, type.joints) };
    case PoseFormat.POSE_JOINTS_QUANTIZED:
      return { joints: decodeJointsQuantized(bytes, type.joints, type.bindLocal) };
    case PoseFormat.POSE_VERTICES_F32:
      return { vertices: decodeVerticesF32(bytes, type.vertices) };
    case PoseFormat.POSE_VERTICES_Q16:
      return { vertices: decodeVerticesQ16(bytes, type.vertices) };
    case PoseFormat.POSE_JOINTS_QUANTIZED_DELTA:
      // Stateless: keys only (a delta throws 'no_baseline'); a stream goes through a DeltaResolver.
      return { joints: decodeJointsDeltaKey(bytes, type.joints, type.bindLocal) };
    case PoseFormat.POSE_STATE:
      throw new WireError('POSE_STATE is sampled from the type\'s clips (the C++ SDK\'s LocalSampler); this decoder does not');
    default:
      throw new WireError(`unknown pose format ${format}`);
  }
}

// Heading (radians about +Z) of CharacterFrame.heading as a quaternion [x, y, z, w].
export function rotationOfHeading(heading) {
  return [0, 0, Math.sin(0.5 * heading), Math.cos(0.5 * heading)];
}

// ---- compact headers (docs/wire-format.md "Compact header"; C++ guff/wire/header_codec.h) ----------

// A header as bits: wide (BigUint64Array: clock, frame), narrow (Uint32Array: position x y z,
// heading, blend weight), index (Uint32Array: state, sequence, following + 1, type, format), and
// the rates its record established: wideRate (BigInt64Array), narrowRate (Int32Array).
export function newHeaderBaseline() {
  return {
    wide: new BigUint64Array(2), narrow: new Uint32Array(5), index: new Uint32Array(5),
    wideRate: new BigInt64Array(2), narrowRate: new Int32Array(5),
  };
}
const HEADER_DEFAULTS = newHeaderBaseline();
const HEADER_FIELDS = 12;

// A minimal LEB128 varint of at most `bits` bits at bytes[at.i] (BigInt when bits > 32); null when
// truncated, overlong or out of range.
function headerVarint(bytes, at, bits) {
  const maxBytes = Math.ceil(bits / 7);
  let v = 0n;
  for (let k = 0; k < maxBytes; ++k) {
    if (at.i >= bytes.length) return null;
    const b = bytes[at.i++];
    if (k === 9 && (b & 0x7e) !== 0) return null; // a 64-bit varint's 10th byte holds bit 63 only
    v |= BigInt(b & 0x7f) << BigInt(7 * k);
    if (!(b & 0x80)) {
      if (k > 0 && b === 0) return null; // overlong
      if (bits < 64 && v >> BigInt(bits) !== 0n) return null; // out of range
      return bits <= 32 ? Number(v) : v;
    }
  }
  return null;
}

// The ticks a header record names (0: absolute), or null when it does not start with a varint.
export function readHeaderTicks(bytes) {
  return headerVarint(bytes, { i: 0 }, 32);
}

// Decodes a compact header record against `base` (the baseline of the frame `ticks` before; null
// or ignored for an absolute record) into `out` (a newHeaderBaseline(), may be base itself).
// Throws WireError 'no_baseline' (a delta without its baseline) or 'malformed'.
export function decodeHeader(bytes, base, out = newHeaderBaseline()) {
  const at = { i: 0 };
  const bad = (why) => new WireError(`compact header: ${why}`, 'malformed');
  const ticks = headerVarint(bytes, at, 32);
  const mask = ticks === null ? null : headerVarint(bytes, at, 32);
  if (ticks === null || mask === null) throw bad('truncated or overlong varint');
  if (mask >>> HEADER_FIELDS !== 0) throw bad(`unknown field in mask 0x${mask.toString(16)}`);
  if (ticks !== 0 && !base) throw new WireError('compact header: a delta without its baseline', 'no_baseline');
  const r = ticks === 0 ? HEADER_DEFAULTS : base;
  const n = BigInt(ticks);
  const wide = [0n, 0n], narrow = [0, 0, 0, 0, 0], index = [0, 0, 0, 0, 0];
  for (let i = 0; i < 2; ++i) {
    let residual = 0n;
    if (mask & (1 << i)) {
      const z = headerVarint(bytes, at, 64);
      if (z === null || z === 0n) throw bad(`field ${i}: bad or zero residual`);
      residual = (z >> 1n) ^ -(z & 1n);
    }
    wide[i] = BigInt.asUintN(64, r.wide[i] + BigInt.asUintN(64, r.wideRate[i]) * n + residual);
  }
  for (let i = 0; i < 5; ++i) {
    let residual = 0;
    if (mask & (1 << (2 + i))) {
      const z = headerVarint(bytes, at, 32);
      if (z === null || z === 0) throw bad(`field ${2 + i}: bad or zero residual`);
      residual = (z >>> 1) ^ -(z & 1);
    }
    narrow[i] = (r.narrow[i] + Math.imul(r.narrowRate[i], ticks) + residual) >>> 0;
  }
  for (let i = 0; i < 5; ++i) {
    index[i] = r.index[i];
    if (!(mask & (1 << (7 + i)))) continue;
    const v = headerVarint(bytes, at, 32);
    if (v === null || v === r.index[i]) throw bad(`field ${7 + i}: bad or unchanged index`);
    index[i] = v;
  }
  if (at.i !== bytes.length) throw bad(`${bytes.length - at.i} trailing bytes`);
  // The rates this record establishes (0 after an absolute one), toward zero as C's division.
  for (let i = 0; i < 2; ++i) {
    out.wideRate[i] = ticks === 0 ? 0n : BigInt.asIntN(64, wide[i] - r.wide[i]) / n;
  }
  for (let i = 0; i < 5; ++i) {
    out.narrowRate[i] = ticks === 0 ? 0 : Math.trunc(((narrow[i] - r.narrow[i]) | 0) / ticks);
  }
  out.wide.set(wide);
  out.narrow.set(narrow);
  out.index.set(index);
  return out;
}

const headerBits = new DataView(new ArrayBuffer(8));
// Writes a decoded header's fields into a proto.js decodeFrame character.
export function applyHeader(h, c) {
  headerBits.setBigUint64(0, h.wide[0], true);
  c.clock = headerBits.getFloat64(0, true);
  headerBits.setBigUint64(0, h.wide[1], true);
  c.frame = headerBits.getFloat64(0, true);
  const f32 = (bits) => {
    headerBits.setUint32(0, bits, true);
    return headerBits.getFloat32(0, true);
  };
  c.position.x = f32(h.narrow[0]);
  c.position.y = f32(h.narrow[1]);
  c.position.z = f32(h.narrow[2]);
  c.heading = f32(h.narrow[3]);
  c.blendWeight = f32(h.narrow[4]);
  c.stateIndex = h.index[0];
  c.sequenceIndex = h.index[1];
  c.followingIndex = (h.index[2] - 1) | 0;
  c.typeIndex = h.index[3];
  c.format = h.index[4];
}
