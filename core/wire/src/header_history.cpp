#include "guff/wire/header_history.h"

#include <algorithm>

namespace guff::net {

HeaderHistory::HeaderHistory(size_t frames, size_t max_characters) : ring_(frames), max_characters_(max_characters) {}

const HeaderBaseline* HeaderHistory::find(uint64_t tick, uint32_t id) const {
  const Entry* e = ring_.committed(tick);
  const Character* c = e != nullptr ? FrameRing<Entry>::character(*e, id) : nullptr;
  return c != nullptr ? &c->baseline : nullptr;
}

const HeaderBaseline* HeaderHistory::find_held(uint32_t id, uint64_t oldest, uint64_t* tick) const {
  const Character* c = nullptr;
  const Entry* e = ring_.newest_held(id, oldest, &c);
  if (e == nullptr) return nullptr;
  *tick = e->tick;
  return &c->baseline;
}

void HeaderHistory::begin_frame(uint64_t tick) {
  Entry& e = ring_.staged();
  e.tick = tick;
  e.held = false;
  e.characters.clear();
  if (e.characters.capacity() < high_characters_) e.characters.reserve(high_characters_ + high_characters_ / 2);
}

bool HeaderHistory::add(uint32_t id, const HeaderBaseline& b) {
  Entry& e = ring_.staged();
  if (e.characters.size() >= max_characters_) return false;
  e.characters.push_back(Character{id, b});
  return true;
}

void HeaderHistory::commit() {
  high_characters_ = std::max(high_characters_, ring_.staged().characters.size());
  ring_.commit();
}

}  // namespace guff::net
