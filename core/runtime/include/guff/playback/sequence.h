#pragma once
// Sequence: a clip played by its segment plan (paper section 3). Immutable; built once per
// sequence of a character type and shared by every character of that type.
//
// Frames are PLAYBACK frames at the reference rate fps_ref (proto/guff/config/v1/character.proto):
// segment k (keyframe k -> k + 1) plays n_k intermediate frames, so it lasts n_k + 1 playback
// frames; the sequence lasts L = sum_k (n_k + 1) frames, playback frame 0 is keyframe 0 and frame
// L the last keyframe. The counts given here already include the designer's timing factor T; the
// adaptive factor is never baked in (it is joined at sampling time, playback/timing.h).
//
// keyframe_position(p) is O(1): a table gives the segment of every integer frame, and the
// segment's start and 1 / (n_k + 1) give the fraction; no search.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "guff/base/math.h"

namespace guff {
class Clip;
}

namespace guff::playback {

class Sequence {
 public:
  // `counts` are the timed intermediate-frame counts, clip->num_frames() - 1 values (negative
  // values count as 0). Empty counts with a multi-frame clip mean 0 per segment.
  Sequence(std::string name, std::shared_ptr<const Clip> clip, std::span<const int> counts, bool cycles,
           bool root_motion);

  const std::string& name() const { return name_; }
  const Clip& clip() const { return *clip_; }
  const std::shared_ptr<const Clip>& clip_ptr() const { return clip_; }
  bool cycles() const { return cycles_; }
  bool root_motion() const { return root_motion_; }
  // L: playback frames from keyframe 0 to the last keyframe.
  int64_t length() const { return length_; }
  std::span<const int> counts() const { return counts_; }

  // The keyframe position (SampleJob's input) of playback frame p; p is clamped to [0, L].
  float keyframe_position(double p) const;

  // The root joint's re-based translation at playback frame p (lerped between keyframes, p
  // clamped to [0, L]): the root motion the clip carries there.
  Vec3 root_translation(double p) const;
  // Root motion of one full pass (Clip::total_delta).
  Vec3 total_delta() const { return total_delta_; }
  // Model-space bounds at p of the pose as this sequence plays it: the file's bounds, minus the
  // root translation when root motion is extracted (the pose then keeps the root in place).
  Aabb bounds(double p) const;

 private:
  std::string name_;
  std::shared_ptr<const Clip> clip_;
  std::vector<int> counts_;
  std::vector<int32_t> segment_of_frame_;  // L + 1 entries: segment of integer frame i
  std::vector<int64_t> start_;             // S_k = sum_{j<k} (n_j + 1), K + 1 entries
  std::vector<double> inverse_length_;     // 1 / (n_k + 1)
  int64_t length_ = 0;
  bool cycles_ = false;
  bool root_motion_ = false;
  Vec3 total_delta_{0.0f};
};

}  // namespace guff::playback
