#pragma once
// The baselines of compact headers (header_codec.h), on both ends: for each of the last `frames`
// frames, its tick and each character's HeaderBaseline, so that a record naming "n ticks before"
// finds its reference. Like JointsHistory: a frame is staged while its records are made (or
// decoded) against the committed ones, then committed; at most max_characters per frame; storage
// kept and reused (no allocation once warm). Not synchronised.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "guff/wire/frame_ring.h"
#include "guff/wire/header_codec.h"

namespace guff::net {

class HeaderHistory {
 public:
  HeaderHistory(size_t frames, size_t max_characters);

  // The baseline character `id` had in the committed frame of `tick`; null when not held. Valid
  // until the next begin_frame.
  const HeaderBaseline* find(uint64_t tick, uint32_t id) const;
  bool holds(uint64_t tick) const { return ring_.committed(tick) != nullptr; }
  // A sender's marks, as JointsHistory's: frames the receiver holds, and a character's newest
  // header among them (tick >= oldest) with its frame's tick; null when none.
  void mark_held(uint64_t tick) { ring_.mark_held(tick); }
  const HeaderBaseline* find_held(uint32_t id, uint64_t oldest, uint64_t* tick) const;

  void begin_frame(uint64_t tick);
  bool add(uint32_t id, const HeaderBaseline& b);  // false (nothing added) beyond max_characters
  void commit();
  void clear() { ring_.clear(); }

 private:
  struct Character {
    uint32_t id;
    HeaderBaseline baseline;
  };
  struct Entry {
    uint64_t tick = 0;
    bool held = false;
    std::vector<Character> characters;  // ascending id after commit
  };
  FrameRing<Entry> ring_;
  size_t max_characters_;
  size_t high_characters_ = 0;
};

}  // namespace guff::net
