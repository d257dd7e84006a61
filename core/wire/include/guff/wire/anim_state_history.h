#pragma once
// The baselines of POSE_STATE deltas on the sending side (guffd's publisher): for each of a
// stream's last `frames` frames, its tick and every character's animation state (a raw frozen
// pose copied into the history's own storage), so that a frame the client acknowledges can be the
// baseline of later delta records (anim_state_codec.h). Like JointsHistory: a frame is staged
// while its records are made against the committed ones, then committed; at most max_characters
// per frame; storage kept and reused. Not synchronised.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "guff/base/math.h"
#include "guff/wire/frame_ring.h"
#include "guff/world/anim_state.h"

namespace guff::net {

class AnimStateHistory {
 public:
  AnimStateHistory(size_t frames, size_t max_characters);

  // The state character `id` had in the committed frame of `tick`; its frozen_pose (if any) views
  // the history's storage, valid until the next begin_frame. False when not held.
  bool find(uint64_t tick, uint32_t id, world::AnimState& out) const;
  bool holds(uint64_t tick) const;
  // As JointsHistory's: frames the receiver holds, and a character's newest state among them.
  void mark_held(uint64_t tick) { ring_.mark_held(tick); }
  bool find_held(uint32_t id, uint64_t oldest, world::AnimState& out, uint64_t* tick) const;

  void begin_frame(uint64_t tick);
  bool add(uint32_t id, const world::AnimState& state);  // false (nothing added) beyond max_characters
  void commit();
  void clear();

 private:
  struct Character {
    uint32_t id;
    uint32_t index;        // into states
    uint32_t pose_offset;  // its frozen pose: poses[pose_offset, + pose_size)
    uint32_t pose_size;
  };
  struct Entry {
    uint64_t tick = 0;
    bool held = false;                  // mark_held
    std::vector<Character> characters;  // ascending id after commit
    std::vector<world::AnimState> states;
    std::vector<Transform> poses;
  };
  FrameRing<Entry> ring_;
  size_t max_characters_;
  size_t high_characters_ = 0, high_poses_ = 0;  // the largest frame committed so far
};

}  // namespace guff::net
