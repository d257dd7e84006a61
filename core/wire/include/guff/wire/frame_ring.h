#pragma once
// The ring both baseline histories (JointsHistory, AnimStateHistory) keep their frames in: `frames`
// committed entries and one staged entry, which commit() makes the newest (the oldest becomes the
// next staged one). An Entry has a `uint64_t tick` (0: empty), a `bool held` (a sender's mark:
// the receiver holds this frame, so it may be a baseline; staging clears it) and sorts its
// `characters` (each with an `id`) on commit.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace guff::net {

template <class Entry>
class FrameRing {
 public:
  explicit FrameRing(size_t frames) : entries_(std::max<size_t>(frames, 1) + 1) {}

  // The committed entry of `tick`, or null.
  const Entry* committed(uint64_t tick) const {
    if (tick == 0) return nullptr;
    for (size_t i = 0; i < entries_.size(); ++i)
      if (i != staged_ && entries_[i].tick == tick) return &entries_[i];
    return nullptr;
  }
  // The entry's character `id`, or null.
  template <class E>
  static const auto* character(const E& e, uint32_t id) {
    const auto it = std::lower_bound(e.characters.begin(), e.characters.end(), id,
                                     [](const auto& c, uint32_t v) { return c.id < v; });
    return it != e.characters.end() && it->id == id ? &*it : nullptr;
  }
  // Marks the committed entry of `tick` (if any) as held by the receiver.
  void mark_held(uint64_t tick) {
    if (tick == 0) return;
    for (size_t i = 0; i < entries_.size(); ++i)
      if (i != staged_ && entries_[i].tick == tick) entries_[i].held = true;
  }
  // The newest committed entry marked held whose tick is at least `oldest` and that holds
  // character `id` (with that character), or null: a character's baseline when frames leave
  // characters out (budgets) or marks arrive late.
  template <class C>
  const Entry* newest_held(uint32_t id, uint64_t oldest, const C** character_out) const {
    const Entry* best = nullptr;
    const C* best_c = nullptr;
    for (size_t i = 0; i < entries_.size(); ++i) {
      const Entry& e = entries_[i];
      if (i == staged_ || e.tick == 0 || !e.held || e.tick < oldest || (best != nullptr && e.tick <= best->tick))
        continue;
      if (const C* c = character(e, id)) {
        best = &e;
        best_c = c;
      }
    }
    *character_out = best_c;
    return best;
  }
  Entry& staged() { return entries_[staged_]; }
  void commit() {
    Entry& e = entries_[staged_];
    std::sort(e.characters.begin(), e.characters.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    size_t oldest = staged_ == 0 ? 1 : 0;  // the smallest tick (an empty entry first) is staged next
    for (size_t i = 0; i < entries_.size(); ++i)
      if (i != staged_ && entries_[i].tick < entries_[oldest].tick) oldest = i;
    staged_ = oldest;
    entries_[staged_].tick = 0;  // never found while staged
  }
  void clear() {
    for (Entry& e : entries_) e.tick = 0;
  }
  size_t frames() const { return entries_.size() - 1; }

 private:
  std::vector<Entry> entries_;
  size_t staged_ = 0;
};

}  // namespace guff::net
