#include "guff/tuning/reduce.h"

#include <algorithm>

#include "guff/rig/clip.h"
#include "guff/tuning/plan.h"

namespace guff::tuning {

double default_tolerance(double model_size) { return model_size * 0.0005 / 1.8; }

namespace {

long long keyframe_bytes(int frames, int joints) {
  return static_cast<long long>(frames) * (static_cast<long long>(joints) * static_cast<long long>(sizeof(Transform)) +
                                           static_cast<long long>(sizeof(Aabb)));
}

}  // namespace

ReductionResult reduce_keyframes(const Clip& clip, PoseShaper& shaper, const KeyframeShapes& original,
                                 std::span<const int> segments, double tolerance, const Progress& progress) {
  ReductionResult r;
  r.tolerance = tolerance;
  const int frames = clip.num_frames();
  const size_t nj = size_t(clip.num_joints());
  r.bytes_before = keyframe_bytes(frames, clip.num_joints()) + 4LL * std::max(frames - 1, 0);
  // Cumulative playback frame of each keyframe under the input plan.
  std::vector<long long> at(size_t(frames), 0);
  for (int k = 1; k < frames; ++k) {
    const int n = size_t(k - 1) < segments.size() ? std::max(segments[size_t(k - 1)], 0) : 0;
    at[size_t(k)] = at[size_t(k - 1)] + n + 1;
  }
  std::vector<Transform> pose(nj);
  std::vector<Vec3> points(size_t(shaper.num_points()));
  // Largest error of frame i interpolated between a and b.
  const auto error_of = [&](int a, int b, int i) {
    const double t =
        static_cast<double>(at[size_t(i)] - at[size_t(a)]) / static_cast<double>(at[size_t(b)] - at[size_t(a)]);
    BlendJob{clip.keyframe(a), clip.keyframe(b), static_cast<float>(t), pose}.run();
    shaper.shape(pose, points);
    const auto ref = original.frame(i);
    double worst = 0.0;
    for (size_t v = 0; v < points.size(); ++v)
      worst = std::max(worst, static_cast<double>(glm::length(points[v] - ref[v])));
    return worst;
  };

  r.kept.push_back(0);
  int a = 0;
  while (a < frames - 1) {
    int best = a + 1;
    double best_error = 0.0;
    int best_worst = -1;
    for (int b = a + 2; b < frames; ++b) {
      double span_error = 0.0;
      int span_worst = -1;
      bool fits = true;
      for (int i = a + 1; i < b; ++i) {
        const double e = error_of(a, b, i);
        if (e > span_error) {
          span_error = e;
          span_worst = i;
        }
        if (!(e <= tolerance)) {
          fits = false;
          break;
        }
      }
      if (!fits) break;
      best = b;
      best_error = span_error;
      best_worst = span_worst;
    }
    if (best_worst >= 0 && best_error >= r.max_error) {
      r.max_error = best_error;
      r.worst_frame = best_worst;
    }
    r.kept.push_back(best);
    a = best;
    if (progress) progress(a, frames - 1);
  }
  if (frames == 1) r.kept.assign(1, 0);
  for (size_t k = 0; k + 1 < r.kept.size(); ++k)
    r.segments.push_back(static_cast<int>(at[size_t(r.kept[k + 1])] - at[size_t(r.kept[k])] - 1));
  r.bytes_after = keyframe_bytes(static_cast<int>(r.kept.size()), clip.num_joints()) +
                  4LL * static_cast<long long>(r.segments.size());
  return r;
}

md5::AnimFile reduced_anim(const md5::AnimFile& anim, std::span<const int> kept) {
  md5::AnimFile out;
  out.commandline = anim.commandline;
  out.frame_rate = anim.frame_rate;
  out.num_animated_components = anim.num_animated_components;
  out.hierarchy = anim.hierarchy;
  out.baseframe = anim.baseframe;
  const size_t nc = size_t(anim.num_animated_components);
  for (int f : kept) {
    if (f < 0 || f >= anim.num_frames) continue;
    if (size_t(f) < anim.bounds.size()) out.bounds.push_back(anim.bounds[size_t(f)]);
    const float* row = anim.frame(f);
    out.components.insert(out.components.end(), row, row + nc);
    ++out.num_frames;
  }
  return out;
}

}  // namespace guff::tuning
