#include "guff/wire/joints_history.h"

#include <algorithm>

namespace guff::net {

JointsHistory::JointsHistory(size_t frames, size_t max_joints)
    : entries_(std::max<size_t>(frames, 1) + 1), max_joints_(max_joints) {}

bool JointsHistory::holds(uint64_t tick) const {
  if (tick == 0) return false;
  for (size_t i = 0; i < entries_.size(); ++i)
    if (i != staged_ && entries_[i].tick == tick) return true;
  return false;
}

bool JointsHistory::find(uint64_t tick, uint32_t id, Found& out) const {
  if (tick == 0) return false;
  for (size_t i = 0; i < entries_.size(); ++i) {
    const Entry& e = entries_[i];
    if (i == staged_ || e.tick != tick) continue;
    const auto it = std::lower_bound(e.characters.begin(), e.characters.end(), id,
                                     [](const Character& c, uint32_t v) { return c.id < v; });
    if (it == e.characters.end() || it->id != id) return false;
    out.codes = std::span<const JointCode>(e.codes.data() + it->offset, it->joints);
    out.step = it->step;
    return true;
  }
  return false;
}

void JointsHistory::begin_frame(uint64_t tick) {
  Entry& e = entries_[staged_];
  e.tick = tick;
  e.characters.clear();
  e.codes.clear();
}

bool JointsHistory::add(uint32_t id, std::span<const JointCode> codes, float step) {
  Entry& e = entries_[staged_];
  if (e.codes.size() + codes.size() > max_joints_) return false;
  e.characters.push_back(
      Character{id, static_cast<uint32_t>(e.codes.size()), static_cast<uint32_t>(codes.size()), step});
  e.codes.insert(e.codes.end(), codes.begin(), codes.end());
  return true;
}

void JointsHistory::commit() {
  Entry& e = entries_[staged_];
  std::sort(e.characters.begin(), e.characters.end(),
            [](const Character& a, const Character& b) { return a.id < b.id; });
  // The oldest committed entry (the smallest tick; an empty one first) is staged next.
  size_t oldest = staged_ == 0 ? 1 : 0;
  for (size_t i = 0; i < entries_.size(); ++i)
    if (i != staged_ && entries_[i].tick < entries_[oldest].tick) oldest = i;
  staged_ = oldest;
  entries_[staged_].tick = 0;  // never found while staged
}

void JointsHistory::clear() {
  for (Entry& e : entries_) e.tick = 0;
}

}  // namespace guff::net
