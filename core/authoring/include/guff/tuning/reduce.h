#pragma once
// Keyframe reduction: the paper argues for storing only real keyframes and letting intermediate
// counts do the in-betweening. Exporters bake every frame as a keyframe; this finds the frames
// that their kept neighbours reproduce by interpolation within a tolerance, drops them, and folds
// them into the intermediate counts so every kept keyframe is reached at the same playback frame
// as before (timing is preserved exactly).
//
// Error metric: for a dropped frame i between kept keyframes a < i < b, the pose is interpolated
// between a and b (translations lerp, rotations slerp, as playback does) at the playback fraction
// t_i = (S_i - S_a) / (S_b - S_a), S = cumulative playback frames of the input plan; the error is
// the largest distance between the points (skinned vertices, or joint origins without a mesh) of
// that pose and of the original frame i. Every dropped frame's error is <= tolerance.

#include <span>
#include <vector>

#include "guff/md5/md5.h"
#include "guff/tuning/shapes.h"

namespace guff::tuning {

// 0.5 mm for a 1.8 m tall model, scaled to the model: size * 0.0005 / 1.8 (model units). size is
// the model's largest extent (shape_size). Doom units are inches: a 72-unit soldier gets 0.02.
double default_tolerance(double model_size);

struct ReductionResult {
  std::vector<int> kept;      // kept keyframes of the input, ascending; first and last always kept
  std::vector<int> segments;  // the folded plan: kept.size() - 1 counts
  double tolerance = 0.0;
  double max_error = 0.0;  // largest error over the dropped frames (0 when none dropped)
  int worst_frame = -1;    // the dropped frame with that error, -1 when none
  // Runtime memory of the keyframes (num_frames * (joints * sizeof(Transform) + sizeof(Aabb)))
  // plus 4 bytes per segment count, before and after.
  long long bytes_before = 0, bytes_after = 0;
};

// Greedy: from each kept keyframe a, the next kept one is the farthest b such that every frame
// between them is reproduced within tolerance (the search stops at the first b that fails).
// `segments` is the input plan (clip.num_frames() - 1 counts); `original` the clip's keyframe
// shapes from the same shaper. O(F^2) shapes in the worst case.
ReductionResult reduce_keyframes(const Clip& clip, PoseShaper& shaper, const KeyframeShapes& original,
                                 std::span<const int> segments, double tolerance, const Progress& progress = {});

// The md5anim keeping only the given frames (ascending, valid): hierarchy and baseframe as they
// were, components and bounds of the kept frames.
md5::AnimFile reduced_anim(const md5::AnimFile& anim, std::span<const int> kept);

}  // namespace guff::tuning
