#include "guff/wire/anim_state_history.h"

#include <algorithm>

namespace guff::net {

AnimStateHistory::AnimStateHistory(size_t frames, size_t max_characters)
    : ring_(frames), max_characters_(max_characters) {}

bool AnimStateHistory::holds(uint64_t tick) const { return ring_.committed(tick) != nullptr; }

bool AnimStateHistory::find(uint64_t tick, uint32_t id, world::AnimState& out) const {
  const Entry* e = ring_.committed(tick);
  const Character* c = e != nullptr ? FrameRing<Entry>::character(*e, id) : nullptr;
  if (c == nullptr) return false;
  out = e->states[c->index];
  out.frozen_pose = std::span<const Transform>(e->poses.data() + c->pose_offset, c->pose_size);
  return true;
}

bool AnimStateHistory::find_held(uint32_t id, uint64_t oldest, world::AnimState& out, uint64_t* tick) const {
  const Character* c = nullptr;
  const Entry* e = ring_.newest_held(id, oldest, &c);
  if (e == nullptr) return false;
  out = e->states[c->index];
  out.frozen_pose = std::span<const Transform>(e->poses.data() + c->pose_offset, c->pose_size);
  *tick = e->tick;
  return true;
}

void AnimStateHistory::begin_frame(uint64_t tick) {
  Entry& e = ring_.staged();
  e.tick = tick;
  e.held = false;
  e.characters.clear();
  e.states.clear();
  e.poses.clear();
  // Room for the largest frame any entry has held (as JointsHistory).
  if (e.characters.capacity() < high_characters_) {
    e.characters.reserve(high_characters_ + high_characters_ / 2);
    e.states.reserve(high_characters_ + high_characters_ / 2);
  }
  if (e.poses.capacity() < high_poses_) e.poses.reserve(high_poses_ + high_poses_ / 2);
}

bool AnimStateHistory::add(uint32_t id, const world::AnimState& state) {
  Entry& e = ring_.staged();
  if (e.characters.size() >= max_characters_) return false;
  e.characters.push_back(Character{id, static_cast<uint32_t>(e.states.size()), static_cast<uint32_t>(e.poses.size()),
                                   static_cast<uint32_t>(state.frozen_pose.size())});
  e.poses.insert(e.poses.end(), state.frozen_pose.begin(), state.frozen_pose.end());
  e.states.push_back(state);
  e.states.back().frozen_pose = {};  // find() views the entry's copy
  return true;
}

void AnimStateHistory::commit() {
  const Entry& e = ring_.staged();
  high_characters_ = std::max(high_characters_, e.characters.size());
  high_poses_ = std::max(high_poses_, e.poses.size());
  ring_.commit();
}

void AnimStateHistory::clear() { ring_.clear(); }

}  // namespace guff::net
