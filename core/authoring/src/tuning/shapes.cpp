#include "guff/tuning/shapes.h"

#include <algorithm>

#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"

namespace guff::tuning {

PoseShaper::PoseShaper(const Skeleton& skeleton, const Mesh* mesh) : skeleton_(&skeleton), mesh_(mesh) {
  const size_t nj = size_t(skeleton.num_joints());
  local_.resize(nj);
  model_.resize(nj);
  palette_.resize(nj);
  num_points_ = mesh != nullptr ? mesh->num_vertices() : skeleton.num_joints();
}

void PoseShaper::shape(std::span<const Transform> local, std::span<Vec3> out) {
  LocalToModelJob l2m;
  l2m.skeleton = skeleton_;
  l2m.local = local;
  l2m.model = model_;
  l2m.run();
  if (mesh_ == nullptr) {
    for (size_t j = 0; j < model_.size() && j < out.size(); ++j) out[j] = model_[j].translation;
    return;
  }
  SkinJob skin;
  skin.mesh = mesh_;
  skin.model = model_;
  skin.palette = palette_;
  skin.positions = out;
  skin.run();
}

void PoseShaper::shape_clip(const Clip& clip, float position, std::span<Vec3> out) {
  SampleJob{&clip, position, local_}.run();
  shape(local_, out);
}

KeyframeShapes shape_keyframes(PoseShaper& shaper, const Clip& clip, const Progress& progress) {
  KeyframeShapes s;
  s.num_frames = clip.num_frames();
  s.num_points = shaper.num_points();
  s.points.assign(size_t(s.num_frames) * size_t(s.num_points), Vec3(0.0f));
  s.centroids.assign(size_t(s.num_frames), Vec3(0.0f));
  for (int f = 0; f < s.num_frames; ++f) {
    std::span<Vec3> out(s.points.data() + size_t(f) * size_t(s.num_points), size_t(s.num_points));
    shaper.shape_clip(clip, static_cast<float>(f), out);
    glm::dvec3 sum(0.0);
    for (const Vec3& p : out) sum += glm::dvec3(p);
    if (s.num_points > 0) s.centroids[size_t(f)] = Vec3(sum / static_cast<double>(s.num_points));
    if (progress) progress(f + 1, s.num_frames);
  }
  return s;
}

std::vector<double> segment_distances(const KeyframeShapes& shapes) {
  std::vector<double> d(size_t(std::max(shapes.num_frames - 1, 0)), 0.0);
  for (int k = 0; k + 1 < shapes.num_frames; ++k) {
    const auto a = shapes.frame(k), b = shapes.frame(k + 1);
    double sum = 0.0;
    for (size_t i = 0; i < a.size(); ++i) sum += static_cast<double>(glm::length(b[i] - a[i]));
    d[size_t(k)] = sum;
  }
  return d;
}

double centred_shape_distance(std::span<const Vec3> a, const Vec3& centroid_a, std::span<const Vec3> b,
                              const Vec3& centroid_b) {
  const size_t n = std::min(a.size(), b.size());
  if (n == 0) return 0.0;
  const Vec3 shift = centroid_a - centroid_b;
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) sum += static_cast<double>(glm::length(a[i] - b[i] - shift));
  return sum / static_cast<double>(n);
}

double shape_size(const KeyframeShapes& shapes) {
  if (shapes.num_frames == 0 || shapes.num_points == 0) return 0.0;
  Aabb box;
  for (const Vec3& p : shapes.frame(0)) box.add(p);
  const Vec3 e = box.size();
  return static_cast<double>(std::max({e.x, e.y, e.z}));
}

}  // namespace guff::tuning
