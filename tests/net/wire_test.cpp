// The pose wire formats against the poses the core computes: exact float32 round trips, the
// documented error bounds of the quantized formats (docs/network.md), sizes, hostile payloads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/world.h"

namespace guff::net {
namespace {

std::shared_ptr<const world::CharacterType> soldier_type() {
  static const auto type = [] {
    auto t = config::sample_character_type(sample::make_soldier());
    EXPECT_TRUE(t.ok());
    return *t;
  }();
  return type;
}

// Poses of the soldier in every state, a few ticks apart (walks, turns, falls, blends).
std::vector<std::vector<Transform>> sample_poses(bool model_space) {
  world::World w;
  EXPECT_TRUE(w.add_type(soldier_type()).ok());
  std::vector<std::vector<Transform>> poses;
  for (const char* state : {"idle", "patrol", "alert", "attack", "shot", "flee", "death"}) {
    world::SpawnParams p;
    p.state = state;
    auto id = w.spawn("soldier", p);
    EXPECT_TRUE(id.ok()) << state;
  }
  std::vector<world::CharacterId> ids;
  for (int t = 0; t < 90; ++t) {
    w.tick(1.0 / 60.0);
    if (t % 7 != 0) continue;
    w.character_ids(ids);
    for (world::CharacterId id : ids) {
      const world::CharacterView v = w.view(id);
      const auto src = model_space ? v.model : v.local;
      poses.emplace_back(src.begin(), src.end());
    }
  }
  return poses;
}

TEST(NetWire, JointsF32RoundTripExactly) {
  for (const auto& pose : sample_poses(false)) {
    std::string bytes;
    encode_joints_f32(pose, bytes);
    ASSERT_EQ(bytes.size(), pose.size() * 28);
    std::vector<Transform> out(pose.size());
    ASSERT_TRUE(decode_joints_f32(bytes, out));
    for (size_t j = 0; j < pose.size(); ++j) {
      EXPECT_EQ(out[j].translation, pose[j].translation);
      EXPECT_EQ(out[j].rotation, pose[j].rotation);
    }
  }
}

TEST(NetWire, QuantizedJointsWithinDocumentedErrorAndUnderFourBytesPerJoint) {
  const auto type = soldier_type();
  const auto bind = type->skeleton().bind_local();
  float worst_angle = 0.0f, worst_translation = 0.0f, worst_bound = 0.0f;
  size_t bytes_total = 0, joints_total = 0;
  for (const auto& pose : sample_poses(false)) {
    std::string bytes;
    encode_joints_quantized(pose, bind, bytes);
    bytes_total += bytes.size();
    joints_total += pose.size();
    ASSERT_EQ(joints_in_quantized(bytes), static_cast<int>(pose.size()));
    std::vector<Transform> out(pose.size());
    ASSERT_TRUE(decode_joints_quantized(bytes, bind, out));
    float range = 0.0f;
    std::memcpy(&range, bytes.data() + 2, 4);
    const float bound = std::max(range * kTranslationErrorOfRange * 1.01f, kStaticTolerance) + 1e-5f;
    worst_bound = std::max(worst_bound, bound);
    for (size_t j = 0; j < pose.size(); ++j) {
      const float angle = rotation_angle_between(out[j].rotation, pose[j].rotation);
      worst_angle = std::max(worst_angle, angle);
      const Vec3 d = glm::abs(out[j].translation - pose[j].translation);
      const float e = std::max(d.x, std::max(d.y, d.z));
      worst_translation = std::max(worst_translation, e);
      EXPECT_LE(e, bound) << "joint " << j;
    }
  }
  EXPECT_LE(worst_angle, kMaxRotationError);
  const double per_joint = static_cast<double>(bytes_total) / static_cast<double>(joints_total);
  EXPECT_LE(per_joint, 4.0);
  std::printf(
      "[ quantized joints: %.3f bytes/joint, max angle error %.5f rad (%.3f deg), max translation "
      "error %.6f units (bound %.6f) ]\n",
      per_joint, static_cast<double>(worst_angle), static_cast<double>(worst_angle) * 57.29578,
      static_cast<double>(worst_translation), static_cast<double>(worst_bound));
}

TEST(NetWire, SkinnedVerticesF32ExactAndQ16WithinBounds) {
  const auto type = soldier_type();
  const Mesh* mesh = type->mesh();
  ASSERT_NE(mesh, nullptr);
  std::vector<JointMatrix> palette(static_cast<size_t>(type->num_joints()));
  std::vector<Vec3> positions(static_cast<size_t>(mesh->num_vertices()));
  float worst_ratio = 0.0f;
  int poses = 0;
  for (const auto& model : sample_poses(true)) {
    if (++poses > 12) break;
    SkinJob job;
    job.mesh = mesh;
    job.model = model;
    job.palette = palette;
    job.positions = positions;
    ASSERT_TRUE(job.run());
    std::string f32, q16;
    encode_vertices_f32(positions, f32);
    encode_vertices_q16(positions, q16);
    EXPECT_EQ(f32.size(), positions.size() * 12);
    EXPECT_EQ(q16.size(), 24 + positions.size() * 6);
    std::vector<Vec3> a(positions.size()), b(positions.size());
    ASSERT_TRUE(decode_vertices_f32(f32, a));
    ASSERT_TRUE(decode_vertices_q16(q16, b));
    Aabb box;
    for (const Vec3& p : positions) box.add(p);
    const Vec3 size = box.size();
    for (size_t i = 0; i < positions.size(); ++i) {
      EXPECT_EQ(a[i], positions[i]);
      for (int c = 0; c < 3; ++c) {
        const float bound = size[c] / 131070.0f * 1.01f + 1e-5f;
        const float e = std::fabs(b[i][c] - positions[i][c]);
        ASSERT_LE(e, bound) << "vertex " << i << " component " << c;
        worst_ratio = std::max(worst_ratio, e / (size[c] > 0 ? size[c] : 1.0f));
      }
    }
  }
  std::printf("[ q16 vertices: max error %.3g of the box size ]\n", static_cast<double>(worst_ratio));
}

TEST(NetWire, MalformedPayloadsAreRejected) {
  const auto bind = soldier_type()->skeleton().bind_local();
  std::vector<Transform> pose(bind.begin(), bind.end());
  pose[3].translation += Vec3(1.0f, 2.0f, 3.0f);
  std::string q;
  encode_joints_quantized(pose, bind, q);
  std::vector<Transform> out(pose.size());
  ASSERT_TRUE(decode_joints_quantized(q, bind, out));
  for (size_t cut = 0; cut < q.size(); ++cut)
    EXPECT_FALSE(decode_joints_quantized(std::string_view(q).substr(0, cut), bind, out)) << cut;
  EXPECT_FALSE(decode_joints_quantized(q + "x", bind, out));
  std::vector<Transform> wrong(pose.size() + 1);
  EXPECT_FALSE(decode_joints_quantized(q, bind, wrong));
  std::string f;
  encode_joints_f32(pose, f);
  EXPECT_FALSE(decode_joints_f32(std::string_view(f).substr(1), out));
  std::vector<Vec3> v(2);
  EXPECT_FALSE(decode_vertices_q16(std::string(23, '\0'), v));
  EXPECT_FALSE(decode_vertices_f32(std::string(25, '\0'), v));
  EXPECT_EQ(vertices_in_q16(std::string(30, '\0')), 1);
}

TEST(NetWire, HeadingRoundTrips) {
  for (float h : {0.0f, 0.5f, -2.0f, 3.0f}) EXPECT_NEAR(heading_of(rotation_of_heading(h)), h, 1e-5f);
}

}  // namespace
}  // namespace guff::net
