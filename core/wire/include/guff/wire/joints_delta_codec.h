#pragma once
// POSE_JOINTS_QUANTIZED_DELTA: quantized parent-relative joints, each record either a key (against
// a fixed reference) or a delta against a baseline record the receiver acknowledged.
// docs/wire-format.md "POSE_JOINTS_QUANTIZED_DELTA" is the byte- and bit-exact specification;
// tests/data/wire/delta/ holds its golden vectors (tests/wire/joints_delta_test.cpp checks them
// both ways, tests/js/wire_golden_test.mjs the JavaScript decoder).
//
// A pose is first quantized into codes (JointCode per joint): the rotation as POSE_JOINTS_QUANTIZED's
// smallest-three word (the same 9-bit grid, the same encoder rule, so the same decoded quaternion
// bit for bit) and the translation, where sent, as integers on a grid of fixed step s (the type's:
// joints_delta_step). A record carries the codes' differences from its reference's codes, which
// are exact integers, so decoding a delta gives exactly the codes, and the pose, a key of the same
// pose would give: the error bounds are the codes' (kMaxRotationError; translations s / 2 plus
// float32 rounding), whatever the chain of deltas.
//
// Layout (little-endian; varint = unsigned LEB128, minimal, at most 5 bytes):
//   key:    u8 1, u16 joint count n, f32 step s, u8 orders, bit stream
//   delta:  u8 2, varint ticks (1..kMaxJointsDeltaTicks), u16 check, u8 orders, bit stream
// orders: bits 0-3 kr (0..9), bits 4-7 kt (0..15), the Exp-Golomb orders of the bit stream's
// rotation and translation residuals. A delta's n and s are its baseline's; `check` is
// joint_codes_check(baseline), so a receiver holding a different record for that tick notices.
// Bit stream, per joint: 1 bit changed; if changed: 1 bit raw (1: 2 bits largest + three 9-bit
// codes; 0: three EG(kr) zigzag residuals of the codes, the largest index kept), 1 bit sent, and
// if sent three EG(kt) zigzag residuals of the translation codes (an unsent reference's are 0).
// The key reference: every joint's largest index 3 (w), codes 256 256 256, unsent.
//
// Encoders append to `out`. Decoders never read outside `in`, never allocate, and leave `out`
// unspecified unless they return kOk.

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "guff/base/math.h"

namespace guff::net {

// One joint's codes. rotation: bits 0-1 the dropped (largest) component, bits 2-28 the three
// kept components' 9-bit codes (the first at bit 2), bit 29 "translation sent". t: the
// translation's codes (value = f32(t) * s) when sent, else 0.
struct JointCode {
  uint32_t rotation = 0;
  int32_t t[3] = {0, 0, 0};
  friend bool operator==(const JointCode&, const JointCode&) = default;
};
inline constexpr uint32_t kJointSentBit = 1u << 29;
inline constexpr int32_t kMaxTranslationCode = (1 << 24) - 1;  // |t| <= this (f32 holds it exactly)
inline constexpr uint8_t kJointsKey = 1;
inline constexpr uint8_t kJointsDelta = 2;
inline constexpr uint32_t kMaxJointsDeltaTicks = 4096;
// The reference of a key record, per joint.
inline constexpr JointCode kKeyReference{3u | (256u << 2) | (256u << 11) | (256u << 20), {0, 0, 0}};

// The translation step for a type whose translations' largest |component| is `range` (over its
// bind pose and every clip's keys): range / 32767.5 (at least 2^-64 / 32767.5), so the error is
// range / 65535, POSE_JOINTS_QUANTIZED's with R = range, and codes of translations within 512
// ranges fit kMaxTranslationCode.
float joints_delta_step(float range);
// The largest finite |component| of `translations`' translations and of `more` (the caller's
// running value): joints_delta_step's input, built over a type's bind pose and clip keys.
// The documented error of a sent translation component t decoded from its code (|t| within
// kMaxTranslationCode steps): half a step, plus the decoder's float32 product rounding.
inline double joints_delta_translation_bound(float step, float t) {
  const double s = static_cast<double>(step);
  return 0.5 * s + 0x1p-23 * (std::fabs(static_cast<double>(t)) + s);
}
float largest_translation(std::span<const Transform> joints, float more = 0.0f);

// The codes of a pose (the encoder rules of docs/wire-format.md): `out` holds local.size().
void quantize_joints(std::span<const Transform> local, std::span<const Transform> bind_local, float step,
                     std::span<JointCode> out);
// The pose of codes: false when a joint is unsent and bind_local has no joint for it.
bool joints_of_codes(std::span<const JointCode> codes, float step, std::span<const Transform> bind_local,
                     std::span<Transform> out);
// A record's 16-bit check of its codes (FNV-1a over 32-bit words: step, n, then each joint's
// rotation and t[0..2]; the 32-bit hash's halves xor-ed).
uint16_t joint_codes_check(std::span<const JointCode> codes, float step);

void encode_joints_key(std::span<const JointCode> codes, float step, std::string& out);
// `baseline` must hold codes.size() codes; ticks in 1..kMaxJointsDeltaTicks.
void encode_joints_delta(std::span<const JointCode> codes, std::span<const JointCode> baseline, float step,
                         uint32_t ticks, std::string& out);

struct JointsRecordHeader {
  bool delta = false;
  uint32_t ticks = 0;  // delta: the baseline is the record of (this frame's tick - ticks)
  uint16_t check = 0;  // delta: joint_codes_check of the baseline
  int joints = 0;      // key only (a delta's is its baseline's)
  float step = 0.0f;   // key only
};
// False when the header is malformed (kind, truncated, ticks out of range, a bad step).
bool read_joints_record_header(std::string_view in, JointsRecordHeader& out);

enum class JointsDecode : uint8_t {
  kOk = 0,
  kMalformed,         // not the layout, or a code out of range
  kNoBaseline,        // a delta and no baseline given
  kBaselineMismatch,  // a delta whose check is not the given baseline's
  kCountMismatch,     // the record's (or baseline's) joint count is not out's
};
const char* to_string(JointsDecode d);

// Decodes a record into codes. A key needs nothing else; a delta needs its baseline's codes and
// step (`baseline` empty: kNoBaseline). `out` may alias `baseline`. `step` gets the record's step.
JointsDecode decode_joint_codes(std::string_view in, std::span<const JointCode> baseline, float baseline_step,
                                std::span<JointCode> out, float& step);

// A key record straight to the pose (no codes kept): what a stateless decoder does. A delta gives
// kNoBaseline; an unsent joint without a bind pose kMalformed.
JointsDecode decode_joints_key(std::string_view in, std::span<const Transform> bind_local, std::span<Transform> out);

}  // namespace guff::net
