#include "guff/rig/linear_skin.h"

#include <algorithm>
#include <cmath>

#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"
#include "jobs/kernels.h"

namespace guff {

Mat3x4 to_mat3x4(const Transform& x) {
  // SkinJob's own matrix (to_matrices), transposed from its column-major layout.
  JointMatrix j;
  to_matrices(std::span<const Transform>(&x, 1), std::span<JointMatrix>(&j, 1));
  Mat3x4 out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out.m[r][c] = j.cols[c][r];
  return out;
}

Mat3x4 operator*(const Mat3x4& a, const Mat3x4& b) {
  Mat3x4 out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      float s = a.m[r][0] * b.m[0][c] + a.m[r][1] * b.m[1][c] + a.m[r][2] * b.m[2][c];
      if (c == 3) s += a.m[r][3];
      out.m[r][c] = s;
    }
  }
  return out;
}

namespace {

// Doom's skin of `model` with the baseline kernel (see the header: the same on every machine).
void doom_skin(const Mesh& mesh, std::span<const Transform> model, std::vector<JointMatrix>& palette,
               std::vector<Vec3>& out) {
  palette.resize(static_cast<size_t>(mesh.num_joints()));
  out.resize(static_cast<size_t>(mesh.num_vertices()));
  to_matrices(model.first(palette.size()), palette);
  kernels::skin_positions_baseline(mesh, palette.data(), out.data());
}

// SkinJob's normals (jobs.cpp, skin_normals), on the bind positions.
void area_weighted_normals(const Mesh& mesh, const std::vector<Vec3>& p, std::vector<Vec3>& n) {
  n.assign(p.size(), Vec3(0.0f));
  for (const auto& tri : mesh.triangles()) {
    const Vec3& a = p[tri[0]];
    const Vec3 f = glm::cross(p[tri[2]] - a, p[tri[1]] - a);
    n[tri[0]] += f;
    n[tri[1]] += f;
    n[tri[2]] += f;
  }
  for (Vec3& v : n) {
    const float len2 = glm::dot(v, v);
    v = len2 > 0.0f ? v * (1.0f / std::sqrt(len2)) : Vec3(0.0f, 0.0f, 1.0f);
  }
}

}  // namespace

Result<LinearSkin> make_linear_skin(const Mesh& mesh, const Skeleton& skeleton) {
  if (skeleton.num_joints() > 65536)
    return Error{"", 0, 0, "linear skin: " + std::to_string(skeleton.num_joints()) + " joints (at most 65536)"};
  if (mesh.num_joints() != skeleton.num_joints())
    return Error{"", 0, 0, "linear skin: the mesh was built for another skeleton"};
  LinearSkin s;
  s.num_joints = skeleton.num_joints();
  s.inverse_bind.reserve(static_cast<size_t>(s.num_joints));
  for (const Transform& b : skeleton.bind_model()) s.inverse_bind.push_back(to_mat3x4(inverse(b)));

  std::vector<JointMatrix> palette;
  doom_skin(mesh, skeleton.bind_model(), palette, s.positions);
  area_weighted_normals(mesh, s.positions, s.normals);

  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  s.joints.resize(nv);
  s.weights.resize(nv);
  const auto offsets = mesh.influence_offsets();
  const auto influences = mesh.influences();
  struct Pick {
    float bias;
    int joint;
  };
  std::vector<Pick> picks;
  for (size_t v = 0; v < nv; ++v) {
    picks.clear();
    for (uint32_t k = offsets[v]; k < offsets[v + 1]; ++k)
      picks.push_back({influences[k].weighted_offset.w, influences[k].joint});
    std::stable_sort(picks.begin(), picks.end(), [](const Pick& a, const Pick& b) { return a.bias > b.bias; });
    if (picks.size() > size_t(LinearSkin::kInfluences)) {
      picks.resize(size_t(LinearSkin::kInfluences));
      ++s.truncated_vertices;
    }
    float sum = 0.0f;
    for (const Pick& p : picks) sum += p.bias;
    std::array<uint16_t, LinearSkin::kInfluences> j{};
    Vec4 w(0.0f);
    for (size_t k = 0; k < picks.size(); ++k) {
      j[k] = static_cast<uint16_t>(picks[k].joint);
      w[static_cast<glm::length_t>(k)] = sum > 0.0f ? picks[k].bias / sum : (k == 0 ? 1.0f : 0.0f);
    }
    s.joints[v] = j;
    s.weights[v] = w;
  }
  return s;
}

bool LinearSkinJob::validate() const {
  if (skin == nullptr) return false;
  const size_t nj = static_cast<size_t>(skin->num_joints);
  return model.size() >= nj && palette.size() >= nj && positions.size() >= skin->positions.size();
}

bool LinearSkinJob::run() const {
  if (!validate()) return false;
  const size_t nj = static_cast<size_t>(skin->num_joints);
  for (size_t j = 0; j < nj; ++j) palette[j] = to_mat3x4(model[j]) * skin->inverse_bind[j];
  const size_t nv = skin->positions.size();
  for (size_t v = 0; v < nv; ++v) {
    const Vec3& p = skin->positions[v];
    const Vec4& w = skin->weights[v];
    Vec3 acc(0.0f);
    for (int k = 0; k < LinearSkin::kInfluences; ++k) {
      if (w[k] == 0.0f) break;  // sorted descending: the rest are padding
      acc += w[k] * transform_point(palette[skin->joints[v][size_t(k)]], p);
    }
    positions[v] = acc;
  }
  return true;
}

ConversionError measure_conversion_error(const LinearSkin& skin, const Mesh& mesh, const Skeleton& skeleton,
                                         std::span<const Clip* const> clips) {
  ConversionError e;
  const size_t nj = static_cast<size_t>(skeleton.num_joints());
  std::vector<Transform> model(nj);
  std::vector<JointMatrix> doom_palette;
  std::vector<Mat3x4> lbs_palette(nj);
  std::vector<Vec3> doom, lbs(skin.positions.size());
  double worst = -1.0;
  auto measure = [&](std::span<const Transform> pose, const auto& label) {
    ++e.poses;
    doom_skin(mesh, pose, doom_palette, doom);
    LinearSkinJob job;
    job.skin = &skin;
    job.model = pose;
    job.palette = lbs_palette;
    job.positions = lbs;
    job.run();
    for (size_t v = 0; v < lbs.size(); ++v) {
      const double dx = double(lbs[v].x) - double(doom[v].x);
      const double dy = double(lbs[v].y) - double(doom[v].y);
      const double dz = double(lbs[v].z) - double(doom[v].z);
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d > worst) {
        worst = d;
        e.worst_pose = label();
        e.worst_vertex = static_cast<int>(v);
      }
    }
  };
  measure(skeleton.bind_model(), [] { return std::string("bind pose"); });
  for (const Clip* clip : clips) {
    if (clip == nullptr || clip->num_joints() != skeleton.num_joints()) continue;
    ++e.clips;
    for (int f = 0; f < clip->num_frames(); ++f) {
      LocalToModelJob l2m;
      l2m.skeleton = &skeleton;
      l2m.local = clip->keyframe(f);
      l2m.model = model;
      l2m.run();
      measure(model, [&] { return "clip " + clip->name() + " keyframe " + std::to_string(f); });
    }
  }
  // The float nearest the worst distance, rounded up so that it is never below it.
  float m = static_cast<float>(std::max(0.0, worst));
  if (static_cast<double>(m) < worst) m = std::nextafter(m, INFINITY);
  e.max_error = m;
  return e;
}

}  // namespace guff
