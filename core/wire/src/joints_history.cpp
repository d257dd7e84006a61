#include "guff/wire/joints_history.h"

#include <algorithm>

namespace guff::net {

JointsHistory::JointsHistory(size_t frames, size_t max_joints) : ring_(frames), max_joints_(max_joints) {}

bool JointsHistory::holds(uint64_t tick) const { return ring_.committed(tick) != nullptr; }

bool JointsHistory::find(uint64_t tick, uint32_t id, Found& out) const {
  const Entry* e = ring_.committed(tick);
  const Character* c = e != nullptr ? FrameRing<Entry>::character(*e, id) : nullptr;
  if (c == nullptr) return false;
  out.codes = std::span<const JointCode>(e->codes.data() + c->offset, c->joints);
  out.step = c->step;
  return true;
}

bool JointsHistory::find_held(uint32_t id, uint64_t oldest, Found& out, uint64_t* tick) const {
  const Character* c = nullptr;
  const Entry* e = ring_.newest_held(id, oldest, &c);
  if (e == nullptr) return false;
  out.codes = std::span<const JointCode>(e->codes.data() + c->offset, c->joints);
  out.step = c->step;
  *tick = e->tick;
  return true;
}

void JointsHistory::begin_frame(uint64_t tick) {
  Entry& e = ring_.staged();
  e.tick = tick;
  e.held = false;
  e.characters.clear();
  e.codes.clear();
  // Every entry gets room for the largest frame any has held (and half again), so frames of
  // varying size (a budget's) stop allocating once each entry has been staged after the largest.
  if (e.characters.capacity() < high_characters_) e.characters.reserve(high_characters_ + high_characters_ / 2);
  if (e.codes.capacity() < high_codes_) e.codes.reserve(high_codes_ + high_codes_ / 2);
}

bool JointsHistory::add(uint32_t id, std::span<const JointCode> codes, float step) {
  Entry& e = ring_.staged();
  if (e.codes.size() + codes.size() > max_joints_) return false;
  e.characters.push_back(
      Character{id, static_cast<uint32_t>(e.codes.size()), static_cast<uint32_t>(codes.size()), step});
  e.codes.insert(e.codes.end(), codes.begin(), codes.end());
  return true;
}

void JointsHistory::commit() {
  const Entry& e = ring_.staged();
  high_characters_ = std::max(high_characters_, e.characters.size());
  high_codes_ = std::max(high_codes_, e.codes.size());
  ring_.commit();
}

void JointsHistory::clear() { ring_.clear(); }

}  // namespace guff::net
