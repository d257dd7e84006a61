#pragma once
// The baselines of POSE_JOINTS_QUANTIZED_DELTA (joints_delta_codec.h), one side of one stream: for
// each of the last `frames` frames, its tick and every character's codes. The sender (guffd's
// publisher) keeps what it sent, the receiver (the SDK's subscription) what it decoded; a delta of
// frame T against tick B is made and decoded against the entry of tick B.
//
// A frame is staged (begin_frame, add) while its records are made or decoded against the
// committed entries, and commit() makes it the newest entry, dropping the oldest: so a record
// never reads an entry the same frame is overwriting. Bounded: at most max_joints joints per
// frame (add refuses beyond); storage is kept and reused, so once warm nothing allocates.
// Not synchronised.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "guff/wire/frame_ring.h"
#include "guff/wire/joints_delta_codec.h"

namespace guff::net {

class JointsHistory {
 public:
  JointsHistory(size_t frames, size_t max_joints);

  struct Found {
    std::span<const JointCode> codes;
    float step = 0.0f;
  };
  // The codes character `id` had in the committed frame of `tick`; false when that frame or the
  // character in it is not held.
  bool find(uint64_t tick, uint32_t id, Found& out) const;
  bool holds(uint64_t tick) const;
  // The sender's side (docs/network.md "Acknowledgements"): marks the committed frame of `tick` as
  // one the receiver holds (it acknowledged it, or decodes every frame and it was written), and
  // finds character `id`'s newest such frame of tick >= oldest (its tick in *tick).
  void mark_held(uint64_t tick) { ring_.mark_held(tick); }
  bool find_held(uint32_t id, uint64_t oldest, Found& out, uint64_t* tick) const;

  // Stages the frame of `tick` (a previous staged frame that was not committed is discarded).
  void begin_frame(uint64_t tick);
  // Adds a character's codes to the staged frame; false (nothing added) beyond max_joints.
  bool add(uint32_t id, std::span<const JointCode> codes, float step);
  // Makes the staged frame the newest entry (the oldest is dropped once `frames` are held).
  void commit();
  // Forgets every entry (a reconnect; a receiver's missing-baseline report).
  void clear();

  size_t frames() const { return ring_.frames(); }

 private:
  struct Character {
    uint32_t id;
    uint32_t offset;
    uint32_t joints;
    float step;
  };
  struct Entry {
    uint64_t tick = 0;                  // 0: empty
    bool held = false;                  // mark_held
    std::vector<Character> characters;  // ascending id after commit
    std::vector<JointCode> codes;
  };
  FrameRing<Entry> ring_;
  size_t max_joints_;
  size_t high_characters_ = 0, high_codes_ = 0;  // the largest frame committed so far
};

}  // namespace guff::net
