#include "guff/rig/bounds_check.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "guff/jobs/jobs.h"

namespace guff {

namespace {

// Largest excess of p over the box along any axis (0 inside).
float outside(const Aabb& box, const Vec3& p) {
  float d = 0.0f;
  for (int a = 0; a < 3; ++a) d = std::max({d, box.min[a] - p[a], p[a] - box.max[a]});
  return d;
}

std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", static_cast<double>(v));
  return buf;
}

}  // namespace

KeyframeBoundsCheck check_keyframe_bounds(const Model& model, const Clip& clip) {
  KeyframeBoundsCheck r;
  const Mesh* mesh = model.mesh.get();
  const Aabb& bind = mesh != nullptr ? mesh->bind_bounds() : Aabb{};
  const Vec3 size = bind.empty() ? Vec3(0.0f) : bind.size();
  r.tolerance = kBoundsToleranceAbsolute + kBoundsToleranceRelative * std::max({size.x, size.y, size.z});
  if (mesh == nullptr || mesh->num_vertices() == 0 || model.skeleton == nullptr) return r;
  const size_t nj = size_t(model.skeleton->num_joints());
  std::vector<Transform> local(nj), pose(nj);
  std::vector<JointMatrix> palette(nj);
  std::vector<Vec3> positions(size_t(mesh->num_vertices()));
  for (int f = 0; f < clip.num_frames(); ++f) {
    if (!SampleJob{&clip, static_cast<float>(f), local}.run()) return r;
    if (!LocalToModelJob{model.skeleton.get(), local, pose}.run()) return r;
    if (!SkinJob{mesh, pose, palette, positions, {}}.run()) return r;
    const Aabb& box = clip.frame_bounds(f);
    bool counted = false;
    for (size_t v = 0; v < positions.size(); ++v) {
      const float d = outside(box, positions[v]);
      if (!(d > r.tolerance)) continue;
      if (!counted) ++r.frames_outside;
      counted = true;
      if (d > r.worst_distance) {
        r.worst_distance = d;
        r.worst_frame = f;
        r.worst_vertex = static_cast<int>(v);
        r.worst_position = positions[v];
      }
    }
  }
  return r;
}

std::vector<Warning> keyframe_bounds_warnings(const Model& model, const Clip& clip, const md5::AnimFile& anim,
                                              std::string_view file_name) {
  const KeyframeBoundsCheck c = check_keyframe_bounds(model, clip);
  if (c.frames_outside == 0) return {};
  const size_t f = size_t(c.worst_frame);
  const md5::SourcePos at = f < anim.bounds_line_at.size() ? anim.bounds_line_at[f] : md5::SourcePos{};
  const Aabb& box = clip.frame_bounds(c.worst_frame);
  const Vec3& p = c.worst_position;
  std::string m = "frame " + std::to_string(c.worst_frame) + ": skinned vertex " + std::to_string(c.worst_vertex) +
                  " at (" + number(p.x) + ", " + number(p.y) + ", " + number(p.z) + ") lies " +
                  number(c.worst_distance) + " units outside the file's bounds (" + number(box.min.x) + ", " +
                  number(box.min.y) + ", " + number(box.min.z) + ") .. (" + number(box.max.x) + ", " +
                  number(box.max.y) + ", " + number(box.max.z) + "); " + std::to_string(c.frames_outside) + " of " +
                  std::to_string(clip.num_frames()) + " keyframes have vertices more than the tolerance " +
                  number(c.tolerance) + " outside their box (Doom culls with these boxes)";
  return {Warning{std::string(file_name), at.line, at.column, std::move(m)}};
}

}  // namespace guff
