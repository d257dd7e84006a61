#pragma once
// Adaptive timing (paper 3.3) and observers (ARCHITECTURE.md "Time, frames and adaptive timing").
//
// The designer's factor T is part of the sequence's counts (playback/sequence.h). The adaptive
// factor a = min(1, fps / fps_ref) is joined with it only when a frame is shown: an observer at
// `fps` sees segment k as a * T * (n_k + 1) frames, i.e. observer frame m is reference frame m / a.
// The authoritative clock is never scaled; only where it is sampled changes. So every observer sees
// the same sequence end at the same wall-clock moment, the slower one with fewer in-between frames,
// and (a <= 1) nobody sees more intermediate frames than the designer planned: an observer faster
// than fps_ref shows reference frames more than once.

#include <cmath>
#include <cstdint>

namespace guff::playback {

// a = min(1, fps / fps_ref); fps <= 0 or fps_ref <= 0 gives 1.
inline double adaptive_factor(double fps, double fps_ref) {
  if (!(fps > 0.0) || !(fps_ref > 0.0)) return 1.0;
  return fps >= fps_ref ? 1.0 : fps / fps_ref;
}

// The joined factor T * a as the paper applies it (for reporting and tools).
inline double joined_timing(double designer_timing, double fps, double fps_ref) {
  return designer_timing * adaptive_factor(fps, fps_ref);
}

// One observer's view of an authoritative clock (reference frames).
class ObserverClock {
 public:
  ObserverClock(double fps, double fps_ref) : factor_(adaptive_factor(fps, fps_ref)) {}

  double factor() const { return factor_; }
  // The observer frame the clock falls in: floor(clock * a) (a tiny tolerance absorbs the
  // rounding of clocks that are sums of dt * fps_ref).
  int64_t frame_index(double clock) const { return static_cast<int64_t>(std::floor(clock * factor_ + 1e-6)); }
  // The reference clock at which observer frame m is shown.
  double reference_clock(int64_t m) const { return static_cast<double>(m) / factor_; }
  // The clock quantised down to the observer's grid.
  double quantise(double clock) const { return reference_clock(frame_index(clock)); }
  // True when the clock has entered a new observer frame since `last` (updated): the moment a
  // stream at this rate should send a frame.
  bool due(double clock, int64_t& last) const {
    const int64_t m = frame_index(clock);
    if (m == last) return false;
    last = m;
    return true;
  }

 private:
  double factor_;
};

}  // namespace guff::playback
