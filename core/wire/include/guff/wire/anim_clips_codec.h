#pragma once
// A character type's playback data for sampling on the client ("sample locally"): its clips and
// sequences (segment plans, cycle and root-motion flags) and fps_ref, as one byte-exact payload
// with a content hash. A receiver that also holds the type's skeleton (names and parents, as
// ListTypes gives them) rebuilds a CharacterType whose sequences sample exactly like the server's,
// so world::sample_local_pose of a replicated AnimState gives the server's pose bit for bit.
// docs/wire-format.md "Clips payload" is the byte layout; tests/data/wire/state/ a golden vector.
//
// The payload is built from what the runtime's public API shows of a clip (Clip::keyframe,
// joint_flags, frame_bounds, frame_rate; Sequence::counts, cycles, root_motion), keys as the
// runtime holds them (full quaternions: an md5anim's x y z would not give back every w bit), and
// stored compactly: per joint which of its values change over the clip, the constant ones once,
// then per frame only the changing ones. Decoding rebuilds each clip with Clip::from_keys.
// encode_type_clips checks its own payload: it decodes it against the type's skeleton and
// compares every keyframe, bound and plan bit for bit, and fails rather than send clips a client
// would sample differently.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "guff/base/result.h"
#include "guff/rig/skeleton.h"
#include "guff/world/character_type.h"

namespace guff::net {

// The payload of a type (appended to nothing: a fresh string). Fails, naming the clip, when a clip
// does not round-trip exactly.
Result<std::string> encode_type_clips(const world::CharacterType& type);

// FNV-1a 64 of a payload's bytes before its last 8, which hold it (little-endian).
uint64_t type_clips_hash(std::string_view payload);

// The content hash a payload carries (its last 8 bytes), or 0 when it is shorter than that.
uint64_t stored_type_clips_hash(std::string_view payload);

// Checks the payload (layout, every count against the bytes left, the hash, the skeleton's joint
// count) and builds a CharacterType named as the payload says, with `skeleton` as its model (no
// mesh), the payload's sequences and an FSM of one state per sequence with the payload's fps_ref.
// Errors say the byte offset and what was expected.
Result<std::shared_ptr<const world::CharacterType>> decode_type_clips(std::string_view payload,
                                                                      std::shared_ptr<const Skeleton> skeleton);

}  // namespace guff::net
