#include "guff/wire/anim_state_history.h"

#include <algorithm>

namespace guff::net {

AnimStateHistory::AnimStateHistory(size_t frames, size_t max_characters)
    : entries_(std::max<size_t>(frames, 1) + 1), max_characters_(max_characters) {}

bool AnimStateHistory::holds(uint64_t tick) const {
  if (tick == 0) return false;
  for (size_t i = 0; i < entries_.size(); ++i)
    if (i != staged_ && entries_[i].tick == tick) return true;
  return false;
}

bool AnimStateHistory::find(uint64_t tick, uint32_t id, world::AnimState& out) const {
  if (tick == 0) return false;
  for (size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    if (i == staged_ || e.tick != tick) continue;
    const auto it = std::lower_bound(e.characters.begin(), e.characters.end(), id,
                                     [](const Character& c, uint32_t v) { return c.id < v; });
    if (it == e.characters.end() || it->id != id) return false;
    out = e.states[it->index];
    out.frozen_pose = std::span<const Transform>(e.poses.data() + it->pose_offset, it->pose_size);
    return true;
  }
  return false;
}

void AnimStateHistory::begin_frame(uint64_t tick) {
  Entry& e = entries_[staged_];
  e.tick = tick;
  e.characters.clear();
  e.states.clear();
  e.poses.clear();
}

bool AnimStateHistory::add(uint32_t id, const world::AnimState& state) {
  Entry& e = entries_[staged_];
  if (e.characters.size() >= max_characters_) return false;
  e.characters.push_back(Character{id, static_cast<uint32_t>(e.states.size()), static_cast<uint32_t>(e.poses.size()),
                                   static_cast<uint32_t>(state.frozen_pose.size())});
  e.poses.insert(e.poses.end(), state.frozen_pose.begin(), state.frozen_pose.end());
  e.states.push_back(state);
  e.states.back().frozen_pose = {};  // find() views the entry's copy
  return true;
}

void AnimStateHistory::commit() {
  Entry& e = entries_[staged_];
  std::sort(e.characters.begin(), e.characters.end(),
            [](const Character& a, const Character& b) { return a.id < b.id; });
  size_t oldest = staged_ == 0 ? 1 : 0;
  for (size_t i = 0; i < entries_.size(); ++i)
    if (i != staged_ && entries_[i].tick < entries_[oldest].tick) oldest = i;
  staged_ = oldest;
  entries_[staged_].tick = 0;
}

void AnimStateHistory::clear() {
  for (Entry& e : entries_) e.tick = 0;
}

}  // namespace guff::net
