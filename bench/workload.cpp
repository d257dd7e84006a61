#include "workload.h"

#include <cmath>
#include <cstdint>

namespace guff::bench {
namespace {

// A small fixed-seed generator (SplitMix64) so the workload is the same on every run.
struct Rng {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform(float lo, float hi) {
    return lo + (hi - lo) * static_cast<float>(next() >> 40) / static_cast<float>(1ull << 24);
  }
};

Quat axis_angle(Vec3 axis, float angle) {
  axis = glm::normalize(axis);
  const float s = std::sin(0.5f * angle);
  return Quat(std::cos(0.5f * angle), axis.x * s, axis.y * s, axis.z * s);
}

}  // namespace

Workload make_w1() {
  constexpr int kJoints = 100, kFrames = 49, kVertices = 5000, kWeights = 4;
  Rng rng{42};
  md5::MeshFile mesh;
  mesh.commandline = "guff W1";
  std::vector<Transform> local(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    local[size_t(j)] =
        Transform{Vec3(rng.uniform(-2, 8), rng.uniform(-3, 3), rng.uniform(-3, 3)),
                  axis_angle(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 1.0f), rng.uniform(-0.5f, 0.5f))};
  }
  std::vector<Transform> model(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    const int parent = j == 0 ? -1 : (j - 1) / 2;
    model[size_t(j)] = parent < 0 ? local[0] : compose(model[size_t(parent)], local[size_t(j)]);
    mesh.joints.push_back(
        {"joint" + std::to_string(j), parent, model[size_t(j)].translation, md5_from_quat(model[size_t(j)].rotation)});
  }
  md5::MeshPart part;
  part.shader = "w1";
  for (int v = 0; v < kVertices; ++v) {
    part.vertices.push_back({Vec2(rng.uniform(0, 1), rng.uniform(0, 1)), v * kWeights, kWeights});
    const int j0 = static_cast<int>(rng.next() % kJoints);
    for (int k = 0; k < kWeights; ++k) {
      const int joint = (j0 + k * 7) % kJoints;
      part.weights.push_back({joint, 0.25f, Vec3(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2))});
    }
  }
  for (int t = 0; t + 2 < kVertices; t += 3) part.triangles.push_back({t, t + 1, t + 2});
  mesh.meshes.push_back(std::move(part));

  md5::AnimFile anim;
  anim.commandline = "guff W1";
  anim.frame_rate = 24;
  anim.num_frames = kFrames;
  anim.num_animated_components = 6 * kJoints;
  std::vector<Vec3> axis(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    anim.hierarchy.push_back({mesh.joints[size_t(j)].name, mesh.joints[size_t(j)].parent, 63, 6 * j});
    anim.baseframe.push_back({local[size_t(j)].translation, md5_from_quat(local[size_t(j)].rotation)});
    axis[size_t(j)] = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  }
  for (int f = 0; f < kFrames; ++f) {
    const float phase = 6.2831853f * static_cast<float>(f) / static_cast<float>(kFrames - 1);
    for (int j = 0; j < kJoints; ++j) {
      const Transform& base = local[size_t(j)];
      const Vec3 t = base.translation + 0.5f * Vec3(std::sin(phase + float(j)), std::cos(phase), std::sin(2 * phase));
      const Quat r = base.rotation * axis_angle(axis[size_t(j)], 0.6f * std::sin(phase + 0.1f * float(j)));
      const Vec3 q = md5_from_quat(r);
      for (float c : {t.x, t.y, t.z, q.x, q.y, q.z}) anim.components.push_back(c);
    }
    anim.bounds.push_back(Aabb{Vec3(-100.0f), Vec3(100.0f)});
  }
  Workload w;
  w.name = "W1";
  auto m = build_model(mesh, "W1");
  if (!m) std::abort();
  w.model = std::move(*m);
  auto clip = Clip::build(anim, *w.model.skeleton, "w1", "W1");
  if (!clip) std::abort();
  w.a = *clip;
  w.b = *clip;
  return w;
}

std::vector<world::CharacterId> spawn_soldier_grid(world::World& w, int n, int tick_every, double dt) {
  std::vector<world::CharacterId> ids;
  ids.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    world::SpawnParams p;
    p.position = Vec3(float(i % 100) * 120.0f, float(i / 100) * 120.0f, 0.0f);
    p.state = i % 2 ? "idle" : "patrol";
    ids.push_back(*w.spawn("soldier", p));
    if (tick_every > 0 && i % tick_every == 0) w.tick(dt);
  }
  return ids;
}

}  // namespace guff::bench
