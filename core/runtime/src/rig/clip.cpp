#include "guff/rig/clip.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "guff/rig/skeleton.h"

namespace guff {

Result<std::shared_ptr<const Clip>> Clip::build(const md5::AnimFile& anim, const Skeleton& skeleton, std::string name,
                                                std::string_view file_name) {
  // Mismatches point into the anim (its numJoints count, the joint's hierarchy line) when it was
  // parsed; an AnimFile made in code has no positions and gives line 0.
  const auto fail_at = [&](md5::SourcePos at, std::string message) {
    return Error{std::string(file_name), at.line, at.column, std::move(message)};
  };
  const auto fail = [&](std::string message) { return fail_at({}, std::move(message)); };
  const auto joint_at = [&](int j) {
    return size_t(j) < anim.hierarchy_at.size() ? anim.hierarchy_at[size_t(j)] : md5::AnimJointPos{};
  };
  const int nj = static_cast<int>(anim.hierarchy.size());
  if (nj != skeleton.num_joints())
    return fail_at(anim.num_joints_at, "anim has " + std::to_string(nj) + " joints but the mesh has " +
                                           std::to_string(skeleton.num_joints()));
  for (int j = 0; j < nj; ++j) {
    const md5::AnimJoint& aj = anim.hierarchy[size_t(j)];
    if (aj.name != skeleton.names()[size_t(j)])
      return fail_at(joint_at(j).name, "joint " + std::to_string(j) + ": anim names it \"" + aj.name +
                                           "\" but the mesh names it \"" + skeleton.names()[size_t(j)] + "\"");
    const int parent = aj.parent < 0 ? -1 : aj.parent;
    if (parent != skeleton.parents()[size_t(j)])
      return fail_at(joint_at(j).parent, "joint " + std::to_string(j) + " (\"" + aj.name + "\"): anim parent " +
                                             std::to_string(parent) + " but mesh parent " +
                                             std::to_string(skeleton.parents()[size_t(j)]));
    if (aj.flags < 0 || aj.flags > 63 ||
        (aj.flags != 0 &&
         (aj.start < 0 || aj.start + std::popcount(unsigned(aj.flags)) > anim.num_animated_components)))
      return fail_at(joint_at(j).name, "joint " + std::to_string(j) + ": animated components out of range");
  }
  if (anim.num_frames <= 0 || anim.frame_rate <= 0) return fail("anim needs frames and a frame rate > 0");
  if (anim.baseframe.size() != size_t(nj) || anim.bounds.size() != size_t(anim.num_frames) ||
      anim.components.size() != size_t(anim.num_frames) * size_t(anim.num_animated_components))
    return fail("anim sections do not match its header counts");

  std::shared_ptr<Clip> c(new Clip());
  c->name_ = std::move(name);
  c->num_joints_ = nj;
  c->num_frames_ = anim.num_frames;
  c->frame_rate_ = anim.frame_rate;
  c->keys_.resize(size_t(nj) * size_t(anim.num_frames));
  c->flags_.resize(size_t(nj));
  c->bounds_ = anim.bounds;
  c->roots_.assign(skeleton.roots().begin(), skeleton.roots().end());

  for (int f = 0; f < anim.num_frames; ++f) {
    const float* values = anim.frame(f);
    for (int j = 0; j < nj; ++j) {
      const md5::AnimJoint& aj = anim.hierarchy[size_t(j)];
      Vec3 t = anim.baseframe[size_t(j)].position;
      Vec3 q = anim.baseframe[size_t(j)].orientation;
      int k = aj.start;
      if (aj.flags & md5::kTx) t.x = values[k++];
      if (aj.flags & md5::kTy) t.y = values[k++];
      if (aj.flags & md5::kTz) t.z = values[k++];
      if (aj.flags & md5::kQx) q.x = values[k++];
      if (aj.flags & md5::kQy) q.y = values[k++];
      if (aj.flags & md5::kQz) q.z = values[k++];
      if (j == 0) {
        // Doom re-bases the root: animated components relative to the baseframe, others 0. Only
        // joint 0 (the motion root); other roots keep their translations as the file has them.
        const Vec3 base = anim.baseframe[0].position;
        t.x = (aj.flags & md5::kTx) ? t.x - base.x : 0.0f;
        t.y = (aj.flags & md5::kTy) ? t.y - base.y : 0.0f;
        t.z = (aj.flags & md5::kTz) ? t.z - base.z : 0.0f;
      }
      c->keys_[size_t(f) * size_t(nj) + size_t(j)] = Transform{t, quat_from_md5(q)};
    }
  }
  for (int j = 0; j < nj; ++j) c->flags_[size_t(j)] = static_cast<uint8_t>(anim.hierarchy[size_t(j)].flags);
  c->total_delta_ = c->keys_[size_t(anim.num_frames - 1) * size_t(nj)].translation;
  return std::shared_ptr<const Clip>(std::move(c));
}

Vec3 Clip::root_translation_at(float position) const {
  const int last = num_frames_ - 1;
  const int k = std::min(static_cast<int>(position), last);
  const int k1 = std::min(k + 1, last);
  const float t = position - static_cast<float>(k);
  const Vec3 a = keyframe(k)[0].translation;
  const Vec3 b = keyframe(k1)[0].translation;
  return a + (b - a) * t;
}

Aabb Clip::origin_bounds_at(float position) const {
  Aabb b = bounds_at(position);
  if (!b.empty()) {
    const Vec3 r = root_translation_at(position);
    b.min -= r;
    b.max -= r;
  }
  return b;
}

Aabb Clip::bounds_at(float position) const {
  if (!(position > 0.0f)) return bounds_[0];
  const float last = last_position();
  if (position >= last) return bounds_.back();
  const int k = static_cast<int>(position);
  Aabb b = bounds_[size_t(k)];
  if (static_cast<float>(k) != position) b.add(bounds_[size_t(k + 1)]);
  return b;
}

}  // namespace guff
