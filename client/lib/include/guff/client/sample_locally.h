#pragma once
// guff::client "sample locally": instead of poses, the server sends each character's animation
// state (a few bytes: guff/wire/anim_state_codec.h) and the client samples the pose itself with
// guff::runtime, from the type's clips (the clips payload, guff/wire/anim_clips_codec.h) and its
// skeleton (ListTypes). The poses are the server's bit for bit: a client sampling locally gets
// exactly the local joints a POSE_LOCAL_F32 client decodes, and with the SDK's decoding
// (pose.h local_to_model, skinning_palette) the same model joints and palette. docs/sdk.md
// "Sampling locally"; the byte layouts are docs/wire-format.md "Animation state" and "Clips payload".
//
// Contract:
// * A LocalSampler keeps, per type, the rebuilt CharacterType (clips, plans) and per character the
//   last `history` states it received, by tick: the baselines later delta records refer to. A
//   delta whose baseline it no longer has (lost, or older than the history) returns
//   StateDecode::kNoBaseline: ask the server for an absolute record (and report the ticks you hold).
// * receive() allocates only while the sampler grows (a new type, a new character, the first frozen
//   pose a history slot holds); after that, nothing.
// * Not synchronised: one LocalSampler per thread. The views it returns are valid until the next
//   non-const call.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/client/types.h"
#include "guff/rig/skeleton.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/world/anim_state.h"
#include "guff/world/character_type.h"

namespace guff::client {

// The runtime skeleton of a ListTypes type: its joint names, parents and bind pose (model space).
Result<std::shared_ptr<const Skeleton>> skeleton_of(const TypeInfo& type);

class LocalSampler {
 public:
  explicit LocalSampler(size_t history = 16);

  // Installs (or replaces) the clips of `type` from its clips payload: checks the content hash, the
  // joint count against the skeleton, that the payload names this type. Characters of a replaced
  // type lose their history.
  Result<bool> add_type(const TypeInfo& type, std::string_view clips_payload);
  // The rebuilt type (null when not installed) and the content hash of its payload (0: none).
  const world::CharacterType* type(uint32_t type_index) const;
  uint64_t clips_hash(uint32_t type_index) const;

  // One character's state record of world tick `tick`: decoded against the baseline it names (a
  // state of this character received before), kept as a baseline for later records, and sampled.
  // On kOk local() holds the pose; on anything else every view is empty and the history is as it was.
  net::StateDecode receive(uint32_t type_index, uint32_t character, uint64_t tick, std::string_view record);

  // The last receive's state and poses. model() and the palettes are computed on demand from
  // local() with pose.h's local_to_model and skinning_palette (the type's inverse bind).
  const world::AnimState* state() const { return ok_ ? &last_->state : nullptr; }
  std::span<const Transform> local() const {
    return ok_ ? std::span<const Transform>(local_) : std::span<const Transform>();
  }
  std::span<const Transform> model();
  std::span<const Mat3x4> palette_3x4();
  std::span<const Mat4> palette_4x4();

  // The newest tick received for a character (0: none): what a client acknowledges.
  uint64_t newest_tick(uint32_t character) const;
  // Drops a character's history (it left the interest, or despawned).
  void forget(uint32_t character);

 private:
  struct Type {
    std::shared_ptr<const world::CharacterType> type;
    uint64_t hash = 0;
    std::vector<int> parents;
    std::vector<Transform> inverse_bind;
  };
  struct Received {
    uint64_t tick = 0;
    bool used = false;
    world::AnimState state;
    std::vector<Transform> pose;  // a raw frozen pose's storage (state.frozen_pose views it)
  };
  struct Character {
    uint32_t type_index = 0;
    std::vector<Received> ring;  // history + 1 slots: a write never lands on the baseline
  };

  size_t history_;
  std::unordered_map<uint32_t, Type> types_;
  std::unordered_map<uint32_t, Character> characters_;
  world::AnimScratch scratch_;
  std::vector<Transform> local_, model_;
  std::vector<Mat3x4> palette_3x4_;
  std::vector<Mat4> palette_4x4_;
  const Type* last_type_ = nullptr;
  const Received* last_ = nullptr;
  bool ok_ = false;
};

}  // namespace guff::client
