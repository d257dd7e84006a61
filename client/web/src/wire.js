// Decoders of guff.v1.CharacterFrame.pose, every PoseFormat (docs/wire-format.md is the
// specification). An ES module without dependencies for browsers and Node alike: only
// Uint8Array, DataView and Math. Every float32 operation is done in double and rounded with
// Math.fround, which gives exactly the float32 result for + - * / and sqrt, so the values are
// bit-for-bit those of the C++ decoders (tests/js/wire_golden_test.mjs checks the golden vectors).
//
// Each decoder takes the pose bytes (a Uint8Array) and the count the character type gives
// (ListTypes: joint_names.length or num_vertices), and returns a Float32Array, or throws a
// WireError when the bytes do not match the format (never reads out of bounds).

const f = Math.fround;

export const PoseFormat = Object.freeze({
  POSE_NONE: 0,
  POSE_LOCAL_F32: 1,
  POSE_MODEL_F32: 2,
  POSE_JOINTS_QUANTIZED: 3,
  POSE_VERTICES_F32: 4,
  POSE_VERTICES_Q16: 5,
});

export class WireError extends Error {
  constructor(message) {
    super(message);
    this.name = 'WireError';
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
  const c = [0, 0, 0, 0];
  for (let j = 0; j < joints; ++j) {
    const sent = bits(1);
    const largest = bits(2);
    let sum = 0;
    for (let i = 0; i < 4; ++i) {
      if (i === largest) continue;
      c[i] = gridValue(bits(ROTATION_BITS), -INV_SQRT2, INV_SQRT2, ROTATION_MAX);
      sum = f(sum + f(c[i] * c[i]));
    }
    c[largest] = f(Math.sqrt(Math.max(0, f(1 - sum))));
    const len = f(Math.sqrt(f(f(f(f(c[0] * c[0]) + f(c[1] * c[1])) + f(c[2] * c[2])) + f(c[3] * c[3]))));
    for (let i = 0; i < 4; ++i) out[7 * j + 3 + i] = f(c[i] / len);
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
    default:
      throw new WireError(`unknown pose format ${format}`);
  }
}

// Heading (radians about +Z) of CharacterFrame.heading as a quaternion [x, y, z, w].
export function rotationOfHeading(heading) {
  return [0, 0, Math.sin(0.5 * heading), Math.cos(0.5 * heading)];
}
