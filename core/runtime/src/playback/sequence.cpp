#include "guff/playback/sequence.h"

#include <algorithm>
#include <cmath>

#include "guff/rig/clip.h"

namespace guff::playback {

Sequence::Sequence(std::string name, std::shared_ptr<const Clip> clip, std::span<const int> counts, bool cycles,
                   bool root_motion)
    : name_(std::move(name)), clip_(std::move(clip)), cycles_(cycles), root_motion_(root_motion) {
  const int segments = std::max(clip_->num_frames() - 1, 0);
  counts_.assign(size_t(segments), 0);
  for (int k = 0; k < segments && size_t(k) < counts.size(); ++k) counts_[size_t(k)] = std::max(counts[size_t(k)], 0);
  start_.resize(size_t(segments) + 1);
  inverse_length_.resize(size_t(segments));
  int64_t s = 0;
  for (int k = 0; k < segments; ++k) {
    start_[size_t(k)] = s;
    const int64_t len = int64_t(counts_[size_t(k)]) + 1;
    inverse_length_[size_t(k)] = 1.0 / static_cast<double>(len);
    s += len;
  }
  start_[size_t(segments)] = s;
  length_ = s;
  // The table that makes the mapping O(1): integer frame i lies in segment segment_of_frame_[i]
  // (frame L, the last keyframe, is the end of the last segment).
  segment_of_frame_.resize(size_t(length_) + 1);
  for (int k = 0; k < segments; ++k)
    for (int64_t i = start_[size_t(k)]; i < start_[size_t(k) + 1]; ++i) segment_of_frame_[size_t(i)] = k;
  segment_of_frame_[size_t(length_)] = std::max(segments - 1, 0);
  total_delta_ = clip_->total_delta();
}

float Sequence::keyframe_position(double p) const {
  if (length_ == 0 || !(p > 0.0)) return 0.0f;  // also NaN -> 0
  if (p >= static_cast<double>(length_)) return static_cast<float>(counts_.size());
  const int32_t k = segment_of_frame_[size_t(static_cast<int64_t>(p))];
  const double within = (p - static_cast<double>(start_[size_t(k)])) * inverse_length_[size_t(k)];
  return static_cast<float>(static_cast<double>(k) + within);
}

Vec3 Sequence::root_translation(double p) const { return clip_->root_translation_at(keyframe_position(p)); }

Aabb Sequence::bounds(double p) const {
  const float kp = keyframe_position(p);
  return root_motion_ ? clip_->origin_bounds_at(kp) : clip_->bounds_at(kp);
}

}  // namespace guff::playback
