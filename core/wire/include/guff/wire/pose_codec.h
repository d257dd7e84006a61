#pragma once
// Pose wire formats of guff.v1.CharacterFrame.pose. docs/wire-format.md is the byte- and bit-exact
// specification (with the error bounds' derivations); tests/data/wire/ holds its golden vectors. Encoders append to
// `out`; decoders return false, leaving `out` unspecified, when the bytes do not match the expected layout or count (a
// truncated or hostile payload never reads out of bounds). Byte order is little-endian; floats are IEEE-754 binary32.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "guff/base/math.h"

namespace guff::net {

// ---- float32 joints (parent-relative or model space): 28 bytes per joint -----------------------
// tx ty tz qx qy qz qw per joint, nothing else.
void encode_joints_f32(std::span<const Transform> pose, std::string& out);
bool decode_joints_f32(std::string_view in, std::span<Transform> out);

// ---- quantized parent-relative joints ------------------------------------------------------------
// Header: uint16 joint count, float32 translation range R. Then one LSB-first bit stream across all
// joints, per joint: 1 bit "translation sent", the rotation as smallest-three (2-bit index of the
// dropped largest component, three 9-bit codes q of the others in x y z w order, value
// -1/sqrt2 + q * sqrt2 / 511), and when sent, three 16-bit codes of x y z (value -R + 2R q / 65535).
// The last byte is padded with zero bits. A translation is sent only where it differs from the
// bind pose by more than kStaticTolerance (i.e. where the sequence animates it); otherwise the
// decoder uses bind_local's. R is the largest finite |component| of the sent translations, at least
// 2^-64 (0 when none is sent). The rebuilt component is >= 0: the decoded quaternion may be the
// negation of the encoded one (the same rotation).
inline constexpr int kRotationBits = 9;
inline constexpr float kStaticTolerance = 1e-4f;
// Documented bounds (docs/wire-format.md "Error bounds" derives them; tests/wire/bounds_test.cpp
// checks them on every clip of the soldier, Bob and BoarMan and on dense random rotations).
// Rotation angle error per joint, radians: first order 2 * sqrt2 / 511 = 0.005535 rad (0.317 deg),
// given the encoder's choice among neighbouring codes, plus margin for second-order terms and
// float32 rounding; measured 0.00547 rad on random rotations.
inline constexpr float kMaxRotationError = 0.0056f;  // 0.321 degrees
// Sent translation error per component, as a fraction of R: half a step (1 / 65535) plus the
// decoder's float32 rounding (at most 5 * 2^-24 R).
inline constexpr float kTranslationErrorOfRange = 1.0f / 65535.0f + 5.0f * 0x1p-24f;
// Unsent translations decode to bind_local's, so their error is below kStaticTolerance.

void encode_joints_quantized(std::span<const Transform> local, std::span<const Transform> bind_local, std::string& out);
bool decode_joints_quantized(std::string_view in, std::span<const Transform> bind_local, std::span<Transform> out);

// ---- skinned vertices ----------------------------------------------------------------------------
// float32: x y z per vertex (12 bytes).
void encode_vertices_f32(std::span<const Vec3> positions, std::string& out);
bool decode_vertices_f32(std::string_view in, std::span<Vec3> out);
// 16-bit: float32 min xyz, float32 max xyz of the vertices' box, then uint16 x y z per vertex
// mapping [min, max] onto [0, 65535] (value min + (max - min) q / 65535; min when max == min).
// Error per component <= vertex_q16_error_bound(min, max).
void encode_vertices_q16(std::span<const Vec3> positions, std::string& out);
bool decode_vertices_q16(std::string_view in, std::span<Vec3> out);
// The vertex count a q16 / f32 payload holds, or -1 when the size is malformed.
int vertices_in_q16(std::string_view in);
// The documented q16 error bound of one component whose box side is [lo, hi]: half a step,
// (hi - lo) / 131070, plus the decoder's float32 rounding, 2^-24 (3 (hi - lo) + max(|lo|, |hi|)).
inline double vertex_q16_error_bound(float lo, float hi) {
  const double span = static_cast<double>(hi) - static_cast<double>(lo);
  const double m = std::max(std::abs(static_cast<double>(lo)), std::abs(static_cast<double>(hi)));
  return span / 131070.0 + 0x1p-24 * (3.0 * span + m);
}
int vertices_in_f32(std::string_view in);
int joints_in_quantized(std::string_view in);

// The heading (radians about +Z) of a world transform whose rotation is about Z only.
float heading_of(const Quat& q);
Quat rotation_of_heading(float heading);

}  // namespace guff::net
