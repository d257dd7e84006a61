// Joint math for drawing: parent-relative joints (7 floats each: tx ty tz qx qy qz qw, as the
// pose decoders of wire.js return them) to model space, and the skinning palette (model ×
// inverse bind, column-major 4×4 as WebGL and three.js want it). Allocation-free: the caller
// owns every output array.

// model[j] = model[parent] × local[j] (rotation then translation), parents precede children.
export function localToModel(local, parents, model) {
  const n = parents.length;
  for (let j = 0; j < n; ++j) {
    const o = 7 * j;
    const p = parents[j];
    if (p < 0) {
      for (let k = 0; k < 7; ++k) model[o + k] = local[o + k];
      continue;
    }
    const q = 7 * p;
    const px = model[q + 3], py = model[q + 4], pz = model[q + 5], pw = model[q + 6];
    const lx = local[o + 3], ly = local[o + 4], lz = local[o + 5], lw = local[o + 6];
    // rotation: parent.q · local.q (Hamilton)
    model[o + 3] = pw * lx + px * lw + py * lz - pz * ly;
    model[o + 4] = pw * ly - px * lz + py * lw + pz * lx;
    model[o + 5] = pw * lz + px * ly - py * lx + pz * lw;
    model[o + 6] = pw * lw - px * lx - py * ly - pz * lz;
    // translation: parent.t + rotate(parent.q, local.t)
    const tx = local[o], ty = local[o + 1], tz = local[o + 2];
    const cx = py * tz - pz * ty, cy = pz * tx - px * tz, cz = px * ty - py * tx; // q.xyz × t
    const dx = py * cz - pz * cy, dy = pz * cx - px * cz, dz = px * cy - py * cx; // q.xyz × (q.xyz × t)
    model[o] = model[q] + tx + 2 * (pw * cx + dx);
    model[o + 1] = model[q + 1] + ty + 2 * (pw * cy + dy);
    model[o + 2] = model[q + 2] + tz + 2 * (pw * cz + dz);
  }
}

// out[16j..] = matrix(model[j]) × inverseBind[16j..] (both column-major 4×4).
export function palette(model, inverseBind, joints, out, offset = 0) {
  for (let j = 0; j < joints; ++j) {
    const o = 7 * j;
    const x = model[o + 3], y = model[o + 4], z = model[o + 5], w = model[o + 6];
    // Rotation matrix of the quaternion (columns), then the translation.
    const m00 = 1 - 2 * (y * y + z * z), m10 = 2 * (x * y + z * w), m20 = 2 * (x * z - y * w);
    const m01 = 2 * (x * y - z * w), m11 = 1 - 2 * (x * x + z * z), m21 = 2 * (y * z + x * w);
    const m02 = 2 * (x * z + y * w), m12 = 2 * (y * z - x * w), m22 = 1 - 2 * (x * x + y * y);
    const tx = model[o], ty = model[o + 1], tz = model[o + 2];
    const b = 16 * j;
    const r = offset + 16 * j;
    for (let c = 0; c < 4; ++c) {
      const b0 = inverseBind[b + 4 * c], b1 = inverseBind[b + 4 * c + 1];
      const b2 = inverseBind[b + 4 * c + 2], b3 = inverseBind[b + 4 * c + 3];
      out[r + 4 * c] = m00 * b0 + m01 * b1 + m02 * b2 + tx * b3;
      out[r + 4 * c + 1] = m10 * b0 + m11 * b1 + m12 * b2 + ty * b3;
      out[r + 4 * c + 2] = m20 * b0 + m21 * b1 + m22 * b2 + tz * b3;
      out[r + 4 * c + 3] = b3;
    }
  }
}
