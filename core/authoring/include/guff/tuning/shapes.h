#pragma once
// Keyframe shapes: the model-space points of every keyframe of a clip (skinned mesh vertices, or
// joint origins when no mesh is at hand). They are what the uniformity distance (paper eq. 1),
// keyframe reduction and the rubber test measure.

#include <functional>
#include <span>
#include <vector>

#include "guff/base/math.h"
#include "guff/jobs/jobs.h"

namespace guff {
class Clip;
class Mesh;
class Skeleton;
}  // namespace guff

namespace guff::tuning {

// Called as work advances (done of total steps); may be empty. Used by the CLI for progress.
using Progress = std::function<void(int done, int total)>;

// Turns a local pose into points: skins the mesh with the jobs (SampleJob is the caller's),
// or, without a mesh, gives the joints' model-space origins. Owns its scratch buffers, sized
// once; shape() does not allocate.
class PoseShaper {
 public:
  // skeleton must outlive the shaper; mesh may be null (joint origins are used).
  PoseShaper(const Skeleton& skeleton, const Mesh* mesh);

  int num_points() const { return num_points_; }
  bool uses_mesh() const { return mesh_ != nullptr; }
  // local: one transform per joint; out: num_points() points.
  void shape(std::span<const Transform> local, std::span<Vec3> out);
  // Samples `clip` at a keyframe position and shapes it.
  void shape_clip(const Clip& clip, float position, std::span<Vec3> out);
  // Scratch the caller may use for a local pose (num_joints transforms).
  std::span<Transform> local_scratch() { return local_; }

 private:
  const Skeleton* skeleton_;
  const Mesh* mesh_;
  int num_points_ = 0;
  std::vector<Transform> local_, model_;
  std::vector<JointMatrix> palette_;
};

struct KeyframeShapes {
  int num_frames = 0;
  int num_points = 0;
  std::vector<Vec3> points;     // frame-major: num_frames * num_points
  std::vector<Vec3> centroids;  // mean point of each frame

  std::span<const Vec3> frame(int f) const {
    return {points.data() + size_t(f) * size_t(num_points), size_t(num_points)};
  }
};

// Shapes every keyframe of the clip (the clip must fit the shaper's skeleton).
KeyframeShapes shape_keyframes(PoseShaper& shaper, const Clip& clip, const Progress& progress = {});

// Paper eq. 1: distance of segment k = sum over points of |p_k - p_{k+1}|, for every segment
// (num_frames - 1 values), accumulated in double.
std::vector<double> segment_distances(const KeyframeShapes& shapes);

// Mean over points of |(a_i - centroid(a)) - (b_i - centroid(b))|: how different two shapes are
// once their centres coincide (the positioning of paper eq. 2 removes the rest).
double centred_shape_distance(std::span<const Vec3> a, const Vec3& centroid_a, std::span<const Vec3> b,
                              const Vec3& centroid_b);

// Largest extent of an axis-aligned box around the points of frame 0 (the model's "size", in
// model units: its height for a standing character). 0 when empty.
double shape_size(const KeyframeShapes& shapes);

}  // namespace guff::tuning
