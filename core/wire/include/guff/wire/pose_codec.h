#pragma once
// Pose wire formats of guff.v1.CharacterFrame.pose (docs/network.md has the byte layouts and the
// error bounds). Encoders append to `out`; decoders return false, leaving `out` unspecified, when
// the bytes do not match the expected layout or count (a truncated or hostile payload never
// reads out of bounds). Byte order is little-endian; floats are IEEE-754 binary32.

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
// Header: uint16 joint count, float32 translation range R. Then one bit stream, per joint:
// 1 bit "translation sent", the rotation as smallest-three (2-bit index of the dropped largest
// component, three 9-bit components in [-1/sqrt2, 1/sqrt2]), and when sent, three 16-bit signed
// components in [-R, R]. A translation is sent only where it differs from the bind pose by more
// than kStaticTolerance (i.e. where the sequence animates it); otherwise the decoder uses
// bind_local's.
inline constexpr int kRotationBits = 9;
inline constexpr float kStaticTolerance = 1e-4f;
// Documented bounds, checked by tests/net/wire_test.cpp on the soldier's clips:
// rotation angle error per joint (radians), and translation error per component as a fraction of R.
// Bound: each stored component is within half a step (sqrt2 / 511 / 2 = 0.00138) and the
// recovered one inherits their error, so 2 |dq| stays below 0.008 rad; measured 0.0060 rad.
inline constexpr float kMaxRotationError = 0.0080f;  // ~0.46 degrees
inline constexpr float kTranslationErrorOfRange = 1.0f / 65534.0f;

void encode_joints_quantized(std::span<const Transform> local, std::span<const Transform> bind_local,
                             std::string& out);
bool decode_joints_quantized(std::string_view in, std::span<const Transform> bind_local,
                             std::span<Transform> out);

// ---- skinned vertices ----------------------------------------------------------------------------
// float32: x y z per vertex (12 bytes).
void encode_vertices_f32(std::span<const Vec3> positions, std::string& out);
bool decode_vertices_f32(std::string_view in, std::span<Vec3> out);
// 16-bit: float32 min xyz, float32 max xyz of the vertices' box, then uint16 x y z per vertex
// mapping [min, max] onto [0, 65535]. Error per component <= (max - min) / 131070 (+ float rounding).
void encode_vertices_q16(std::span<const Vec3> positions, std::string& out);
bool decode_vertices_q16(std::string_view in, std::span<Vec3> out);
// The vertex count a q16 / f32 payload holds, or -1 when the size is malformed.
int vertices_in_q16(std::string_view in);
int vertices_in_f32(std::string_view in);
int joints_in_quantized(std::string_view in);

// The heading (radians about +Z) of a world transform whose rotation is about Z only.
float heading_of(const Quat& q);
Quat rotation_of_heading(float heading);

}  // namespace guff::net
