#pragma once
// The World's character id allocator: generational slots (the id layout is in world.h,
// "Character ids"). An id is (generation << kCharacterSlotBits) | slot. Slot 0 is reserved, so no
// id is 0 (kNoId). A live slot records where its character is (pool, index into the pool); a
// free slot waits in a FIFO list threaded through the table itself (no allocation).
//
// * acquire() takes the oldest free slot (FIFO spreads reuse over every free slot, which delays
//   the generation wrap) or, when none is free, appends a new slot: the table grows only up to the
//   peak number of live characters, and never beyond `max_slots` (then acquire() returns kNoId).
// * release() bumps the slot's generation (mod kCharacterGenerations) and appends it to the free
//   list, so the released id, and every older id of that slot, is stale at once.
// * A slot's generation is that of its current occupant (live) or of the next one (free).
//
// Owned by the World (its owner thread); not thread-safe.

#include <cstdint>
#include <vector>

#include "guff/base/assert.h"
#include "guff/world/world.h"

namespace guff::world {

class SlotTable {
 public:
  static constexpr uint32_t kEnd = 0;  // end of the free list (slot 0 is never free)

  struct Slot {
    int32_t pool = -1;   // -1: free
    int32_t index = -1;  // index into the pool's characters
    uint32_t generation = 0;
    uint32_t next_free = kEnd;
  };

  // max_slots counts slot 0: at most max_slots - 1 characters live at once.
  explicit SlotTable(uint32_t max_slots = kMaxCharacters + 1) : max_slots_(max_slots) { slots_.resize(1); }

  static constexpr uint32_t slot_of(CharacterId id) { return character_slot(id); }
  static constexpr uint32_t generation_of(CharacterId id) { return character_generation(id); }
  static constexpr CharacterId make_id(uint32_t slot, uint32_t generation) {
    return (generation << kCharacterSlotBits) | slot;
  }

  // The live slot of `id`, or null (kNoId, a slot never handed out, a free slot, a stale
  // generation).
  const Slot* find(CharacterId id) const {
    const uint32_t s = slot_of(id);
    if (s == 0 || s >= slots_.size()) return nullptr;
    const Slot& slot = slots_[s];
    return slot.pool >= 0 && slot.generation == generation_of(id) ? &slot : nullptr;
  }
  Slot* find(CharacterId id) { return const_cast<Slot*>(static_cast<const SlotTable&>(*this).find(id)); }

  // A fresh id whose slot is marked live at (pool, index); kNoId when max_slots - 1 are live.
  // Allocates only while the table grows past its peak.
  CharacterId acquire(int32_t pool, int32_t index) {
    GUFF_ASSERT(pool >= 0 && index >= 0);
    uint32_t s = free_head_;
    if (s != kEnd) {
      free_head_ = slots_[s].next_free;
      if (free_head_ == kEnd) free_tail_ = kEnd;
      --free_count_;
    } else {
      if (slots_.size() >= max_slots_) return kNoId;
      s = static_cast<uint32_t>(slots_.size());
      slots_.emplace_back();
    }
    Slot& slot = slots_[s];
    GUFF_ASSERT(slot.pool < 0);  // a slot on the free list is free
    slot.pool = pool;
    slot.index = index;
    slot.next_free = kEnd;
    return make_id(s, slot.generation);
  }

  // Frees a live id's slot. Releasing an id that is not live is a broken contract (the World
  // checks find() first).
  void release(CharacterId id) {
    Slot* slot = find(id);
    GUFF_ASSERT(slot != nullptr);
    slot->pool = slot->index = -1;
    slot->generation = (slot->generation + 1) & (kCharacterGenerations - 1);
    push_free(slot_of(id));
  }

  // Number of slots, slot 0 included (the table's memory: peak live count + 1).
  size_t size() const { return slots_.size(); }
  size_t capacity() const { return slots_.capacity(); }
  size_t free_count() const { return free_count_; }
  uint32_t max_slots() const { return max_slots_; }
  const Slot& slot(uint32_t s) const { return slots_[s]; }

  // ---- snapshots ---------------------------------------------------------------------------------
  // The free list, oldest first.
  template <class F>
  void for_each_free(F&& f) const {
    for (uint32_t s = free_head_; s != kEnd; s = slots_[s].next_free) f(s);
  }
  // Rebuilds the table: `generations` of slots 1..n, every slot free and unlinked. The caller then
  // marks the live ones (set_live) and links the free ones in order (push_free).
  void reset(const std::vector<uint16_t>& generations) {
    slots_.assign(generations.size() + 1, Slot{});
    for (size_t i = 0; i < generations.size(); ++i) slots_[i + 1].generation = generations[i];
    free_head_ = free_tail_ = kEnd;
    free_count_ = 0;
  }
  void set_live(uint32_t s, int32_t pool, int32_t index) {
    GUFF_ASSERT(s != 0 && s < slots_.size());
    slots_[s].pool = pool;
    slots_[s].index = index;
  }
  void push_free(uint32_t s) {
    GUFF_ASSERT(s != 0 && s < slots_.size() && slots_[s].pool < 0);
    slots_[s].next_free = kEnd;
    if (free_tail_ == kEnd) {
      free_head_ = s;
    } else {
      slots_[free_tail_].next_free = s;
    }
    free_tail_ = s;
    ++free_count_;
  }

 private:
  std::vector<Slot> slots_;
  uint32_t free_head_ = kEnd, free_tail_ = kEnd;
  size_t free_count_ = 0;
  uint32_t max_slots_;
};

}  // namespace guff::world
