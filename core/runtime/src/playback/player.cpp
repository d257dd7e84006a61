#include "guff/playback/player.h"

#include <algorithm>
#include <cmath>

namespace guff::playback {

void Player::start(int32_t index, const Sequence& s, double at) {
  sequence = index;
  cycles = 0;
  frame = std::clamp(at, 0.0, static_cast<double>(s.length()));
  ended = false;
}

Advance Player::advance(const Sequence& s, double frames, bool may_cycle) {
  Advance r;
  if (ended || !(frames > 0.0)) return r;
  const double length = static_cast<double>(s.length());
  const double from = frame;
  double to = frame + frames;
  if (length <= 0.0) {
    // One keyframe: nothing moves; a sequence that may not cycle has ended at once.
    if (!may_cycle) ended = r.ended_now = true;
    return r;
  }
  if (may_cycle) {
    if (to >= length) {
      const double w = std::floor(to / length);
      r.wraps = static_cast<int>(w);
      to -= w * length;
      cycles += r.wraps;
    }
  } else if (to >= length) {
    to = length;
    ended = r.ended_now = true;
  }
  frame = to;
  if (s.root_motion()) {
    // Doom's GetDelta: the root displacement between the two clock values, each wrap past the
    // end adding one total delta (the clip's root motion of a whole pass).
    r.root_delta = s.root_translation(to) - s.root_translation(from) + static_cast<float>(r.wraps) * s.total_delta();
  }
  return r;
}

}  // namespace guff::playback
