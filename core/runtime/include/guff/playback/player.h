#pragma once
// Player: the playback state of one sequence for one character. A plain value (no pointers, no
// allocation): a character holds two (current and following) and snapshots copy them bitwise.
//
// The clock is a playback frame in [0, L] at the reference rate. advance() moves it forward;
// a sequence that may cycle wraps (frame -= L, cycles += 1); one that may not stops at L, ends and
// holds its last keyframe.

#include <cstdint>

#include "guff/base/math.h"
#include "guff/playback/sequence.h"

namespace guff::playback {

// What one advance() did.
struct Advance {
  int wraps = 0;           // times the clock wrapped past L (cycling only)
  bool ended_now = false;  // reached L this call and holds (not cycling)
  Vec3 root_delta{0.0f};   // root translation change over the interval, wraps included (Doom's
                           // GetDelta: each wrap adds one total delta); zero without root motion
};

struct Player {
  int32_t sequence = -1;  // index into the character type's sequences; -1: none
  int32_t cycles = 0;     // completed wraps since start
  double frame = 0.0;     // playback frame in [0, L]
  bool ended = false;     // held at L (a sequence that may not cycle)

  // Starts sequence `index` at playback frame `frame` (clamped to [0, L]).
  void start(int32_t index, const Sequence& s, double at = 0.0);
  // Moves the clock `frames` >= 0 playback frames; `may_cycle` says whether it wraps at L (the
  // sequence's own flag when playing alone, the transition's current/following_cycles during a
  // blend). Root motion is measured when the sequence has it.
  Advance advance(const Sequence& s, double frames, bool may_cycle);
  // The keyframe position to sample.
  float keyframe(const Sequence& s) const { return s.keyframe_position(frame); }
};

}  // namespace guff::playback
