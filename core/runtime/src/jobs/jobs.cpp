#include "guff/jobs/jobs.h"

#include <cmath>

#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"
#include "jobs/kernels.h"


namespace guff {

// ---- SampleJob -----------------------------------------------------------------------------------

bool SampleJob::validate() const {
  return clip != nullptr && !std::isnan(position) && output.size() >= size_t(clip->num_joints());
}

bool SampleJob::run() const {
  if (!validate()) return false;
  const int nj = clip->num_joints();
  const int nf = clip->num_frames();
  const float last = clip->last_position();
  const float p = position <= 0.0f ? 0.0f : (position >= last ? last : position);
  int k = static_cast<int>(p);
  if (k > nf - 2) k = nf > 1 ? nf - 2 : 0;
  const float t = nf > 1 ? p - static_cast<float>(k) : 0.0f;
  const Transform* a = clip->keyframe(k).data();
  const Transform* b = nf > 1 ? clip->keyframe(k + 1).data() : a;
  kernels::interpolate(a, b, t, output.data(), size_t(nj));
  return true;
}

// ---- BlendJob ------------------------------------------------------------------------------------

bool BlendJob::validate() const {
  return a.size() == b.size() && output.size() >= a.size() && weight >= 0.0f && weight <= 1.0f;
}

bool BlendJob::run() const {
  if (!validate()) return false;
  kernels::interpolate(a.data(), b.data(), weight, output.data(), a.size());
  return true;
}

// ---- LocalToModelJob -----------------------------------------------------------------------------

bool LocalToModelJob::validate() const {
  if (skeleton == nullptr) return false;
  const size_t n = size_t(skeleton->num_joints());
  if (local.size() < n || model.size() < n) return false;
  // model must not alias local: each model joint reads its parent's model transform.
  const auto* l0 = local.data();
  const auto* m0 = model.data();
  return m0 + n <= l0 || l0 + n <= m0;
}

bool LocalToModelJob::run() const {
  if (!validate()) return false;
  const int n = skeleton->num_joints();
  const int* parents = skeleton->parents().data();
  const int* order = skeleton->breadth_first_order().data();
  const Transform* l = local.data();
  Transform* m = model.data();
  // The breadth-first order starts with the roots (usually only joint 0).
  const int num_roots = static_cast<int>(skeleton->roots().size());
  for (int k = 0; k < num_roots; ++k) m[order[k]] = compose(root, l[order[k]]);
  for (int k = num_roots; k < n; ++k) {
    const int i = order[k];
    const Transform& p = m[parents[i]];
    m[i].translation = p.translation + rotate(p.rotation, l[i].translation);
    m[i].rotation = p.rotation * l[i].rotation;
  }
  return true;
}

// ---- SkinJob -------------------------------------------------------------------------------------

void to_matrices(std::span<const Transform> model, std::span<JointMatrix> out) {
  const size_t n = std::min(model.size(), out.size());
  for (size_t i = 0; i < n; ++i) {
    const Quat& q = model[i].rotation;
    const float xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    const float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    const float wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    float(&c)[4][4] = out[i].cols;
    c[0][0] = 1.0f - 2.0f * (yy + zz);
    c[0][1] = 2.0f * (xy + wz);
    c[0][2] = 2.0f * (xz - wy);
    c[0][3] = 0.0f;
    c[1][0] = 2.0f * (xy - wz);
    c[1][1] = 1.0f - 2.0f * (xx + zz);
    c[1][2] = 2.0f * (yz + wx);
    c[1][3] = 0.0f;
    c[2][0] = 2.0f * (xz + wy);
    c[2][1] = 2.0f * (yz - wx);
    c[2][2] = 1.0f - 2.0f * (xx + yy);
    c[2][3] = 0.0f;
    const Vec3& t = model[i].translation;
    c[3][0] = t.x;
    c[3][1] = t.y;
    c[3][2] = t.z;
    c[3][3] = 0.0f;
  }
}

bool SkinJob::validate() const {
  if (mesh == nullptr) return false;
  const size_t nj = size_t(mesh->num_joints());
  const size_t nv = size_t(mesh->num_vertices());
  return model.size() >= nj && palette.size() >= nj && positions.size() >= nv &&
         (normals.empty() || normals.size() >= nv);
}

namespace {

void skin_normals(const Mesh& mesh, const Vec3* positions, Vec3* normals) {
  const int nv = mesh.num_vertices();
  for (int v = 0; v < nv; ++v) normals[v] = Vec3(0.0f);
  // Doom's front faces are clockwise (right-hand rule on a, b, c points inward), so the outward
  // face normal is (c - a) x (b - a). Its length is twice the area: area weighting for free.
  for (const auto& tri : mesh.triangles()) {
    const Vec3& a = positions[tri[0]];
    const Vec3 n = glm::cross(positions[tri[2]] - a, positions[tri[1]] - a);
    normals[tri[0]] += n;
    normals[tri[1]] += n;
    normals[tri[2]] += n;
  }
  for (int v = 0; v < nv; ++v) {
    const float len2 = glm::dot(normals[v], normals[v]);
    normals[v] = len2 > 0.0f ? normals[v] * (1.0f / std::sqrt(len2)) : Vec3(0.0f, 0.0f, 1.0f);
  }
}

}  // namespace

bool SkinJob::run() const {
  if (!validate()) return false;
  to_matrices(model.first(size_t(mesh->num_joints())), palette);
  kernels::skin_positions(*mesh, palette.data(), positions.data());
  if (!normals.empty()) skin_normals(*mesh, positions.data(), normals.data());
  return true;
}

}  // namespace guff
