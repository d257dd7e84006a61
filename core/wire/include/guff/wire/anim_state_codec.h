#pragma once
// The replicated animation state on the wire (world::AnimState, guff/world/anim_state.h): a compact,
// byte-exact record, absolute or a delta against a baseline state the receiver holds.
// docs/wire-format.md "Animation state" is the specification; tests/data/wire/state/ holds the
// golden vectors (tests/wire/anim_state_codec_test.cpp checks them both ways).
//
// Layout (little-endian; varint = unsigned LEB128, minimal length, at most 5 bytes):
//   u8 kind: 1 absolute, 2 delta
//   delta only: varint ticks, the world ticks from the baseline's tick to this one (<= kMaxDeltaTicks)
//   varint mask: the fields present (AnimStateField bits), then those fields in bit order.
// A field that is absent keeps the REFERENCE's value: the default state for an absolute record,
// for a delta the baseline advanced `ticks` ticks (world::advance_anim_state: the clocks moved as
// the World's tick moves them, no transition). So a tick where only the clocks advanced is 3
// bytes. A present field must differ (bitwise) from the reference's, the blend's fields appear only
// while blending and the frozen side only while frozen: every state has exactly one encoding per
// reference, and decode(encode(s)) == s bit for bit.
//
// Encoders append to `out` and return false (appending nothing) for a state that is not valid and
// canonical for `seqs` (world::valid_anim_state, canonical_anim_state) or ticks > kMaxDeltaTicks.
// Decoders never read outside `in` and allocate nothing; seqs are the type's sequences (a delta's
// prediction replays their clocks).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "guff/base/math.h"
#include "guff/playback/sequence.h"
#include "guff/world/anim_state.h"

namespace guff::net {

enum AnimStateField : uint32_t {
  kFieldFlags = 1u << 0,              // u8: the state's flags (AnimStateFlag)
  kFieldCurrentSequence = 1u << 1,    // varint
  kFieldCurrentFrame = 1u << 2,       // f64
  kFieldFollowingSequence = 1u << 3,  // varint                       (blending only)
  kFieldFollowingFrame = 1u << 4,     // f64                          (blending only)
  kFieldBlendFrames = 1u << 5,        // varint B                     (blending only)
  kFieldElapsed = 1u << 6,            // f64                          (blending only)
  kFieldOffset = 1u << 7,             // 3 x f32 x y z                (blending only)
  kFieldBack = 1u << 8,               // f64
  kFieldStep = 1u << 9,               // f64
  kFieldFreeze = 1u << 10,            // the frozen side              (frozen only)
};
inline constexpr uint32_t kAnimStateFields = 11;

// The flags byte (a core's, in the record and in each freeze level); bit 7 is 0.
enum AnimStateFlag : uint8_t {
  kFlagCurrentEnded = 1u << 0,
  kFlagBlending = 1u << 1,
  kFlagFrozen = 1u << 2,
  kFlagFollowingEnded = 1u << 3,
  kFlagCurrentCycles = 1u << 4,
  kFlagFollowingCycles = 1u << 5,
  kFlagVertexBlend = 1u << 6,
};

inline constexpr uint8_t kAnimStateAbsolute = 1;
inline constexpr uint8_t kAnimStateDelta = 2;
// A delta's prediction replays up to this many ticks (68 s at 60 Hz); older baselines: absolute.
inline constexpr uint32_t kMaxDeltaTicks = 4096;

// Absolute record.
bool encode_anim_state(std::span<const playback::Sequence> seqs, const world::AnimState& state, std::string& out);
// Delta against `baseline` (the state of the tick `ticks` before this one).
bool encode_anim_state_delta(std::span<const playback::Sequence> seqs, const world::AnimState& state,
                             const world::AnimState& baseline, uint32_t ticks, std::string& out);

// What a record says before it is decoded: whether it needs a baseline and of which tick.
struct AnimStateHeader {
  bool delta = false;
  uint32_t ticks = 0;  // delta only: the baseline is the state of (this tick - ticks)
};
bool read_anim_state_header(std::string_view in, AnimStateHeader& out);

enum class StateDecode : uint8_t {
  kOk = 0,
  kMalformed,   // not the layout: bad kind, truncated, trailing bytes, a field out of place or unchanged
  kNoBaseline,  // a delta and no baseline given (ask for an absolute record)
  kInvalid,     // well formed, but not a valid state for seqs (an index out of range, a non-finite number)
  kBadBuffer,   // the state has a frozen pose and frozen_storage holds fewer than the type's joints
};
const char* to_string(StateDecode s);

// Decodes a record into `out`. A frozen pose (the frozen side as a pose, not a chain) is written
// into frozen_storage and out.frozen_pose views it; a delta that keeps the baseline's pose copies it
// there (frozen_storage may be the baseline's own storage). `baseline` may be null for an absolute
// record and may alias `out`. On an error `out` is unchanged.
StateDecode decode_anim_state(std::string_view in, std::span<const playback::Sequence> seqs,
                              const world::AnimState* baseline, world::AnimState& out,
                              std::span<Transform> frozen_storage);

}  // namespace guff::net
