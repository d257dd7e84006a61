// World::skin: the skinned vertices a vertex client receives, and the paper's per-vertex
// cross-fade when a transition asks for it (Transition.cross_fade = CROSS_FADE_VERTICES).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "guff/config/character_type.h"
#include "guff/config/sample_character.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/world/world.h"
#include "support/alloc_counter.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

constexpr double kTick = 1.0 / 60.0;

// The soldier with its detect transitions (idle/patrol -> alert) cross-fading vertices.
std::shared_ptr<const world::CharacterType> vertex_fade_soldier() {
  static const auto t = [] {
    config::v1::Character c = *config::make_sample_character(soldier_data());
    for (auto& tr : *c.mutable_transitions())
      if (tr.event() == "detect") tr.set_cross_fade(config::v1::Transition::CROSS_FADE_VERTICES);
    auto r = config::sample_character_type(soldier_data(), c);
    return r.ok() ? *r : nullptr;
  }();
  return t;
}

// One side of a blend sampled on its own, the way the animator samples a side.
std::vector<Vec3> skin_side(const world::CharacterType& type, std::string_view sequence, double frame) {
  const auto& seq = type.sequences()[size_t(type.find_sequence(sequence))];
  const size_t n = size_t(type.num_joints());
  std::vector<Transform> local(n), model(n);
  SampleJob{&seq.clip(), seq.keyframe_position(frame), local}.run();
  if (seq.root_motion()) local[0].translation = Vec3(0.0f);
  LocalToModelJob{&type.skeleton(), local, model}.run();
  std::vector<JointMatrix> palette(n);
  std::vector<Vec3> v(size_t(type.mesh()->num_vertices()));
  EXPECT_TRUE((SkinJob{type.mesh(), model, palette, v, {}}.run()));
  return v;
}

std::vector<Vec3> skin_model(const world::CharacterType& type, std::span<const Transform> model) {
  std::vector<JointMatrix> palette(model.size());
  std::vector<Vec3> v(size_t(type.mesh()->num_vertices()));
  EXPECT_TRUE((SkinJob{type.mesh(), model, palette, v, {}}.run()));
  return v;
}

struct Alerted {
  world::World w;
  world::CharacterId id = 0;
  explicit Alerted(std::shared_ptr<const world::CharacterType> type) {
    EXPECT_TRUE(w.add_type(type).ok());
    world::SpawnParams p;
    p.state = "idle";
    id = *w.spawn("soldier", p);
    for (int i = 0; i < 20; ++i) w.tick(kTick);  // into idle's cycle
    w.add_entity(world::EntityKind::kEnemy, Vec3(250.0f, 0.0f, 40.0f));
    // Tick into the middle of the idle -> alert blend.
    for (int i = 0; i < 400 && !(w.view(id).blend_weight > 0.4f); ++i) w.tick(kTick);
  }
};

TEST(WorldSkin, JointCrossFadeSkinsTheBlendedModelPose) {
  Alerted a(soldier_type());
  const auto v = a.w.view(a.id);
  ASSERT_EQ(v.following, "alert");
  ASSERT_GT(v.blend_weight, 0.4f);
  ASSERT_LT(v.blend_weight, 1.0f);
  EXPECT_FALSE(v.vertex_blend);
  std::vector<Vec3> got(size_t(v.type->mesh()->num_vertices()));
  world::SkinScratch scratch;
  ASSERT_TRUE(a.w.skin(a.id, 0.0, got, scratch));
  const auto want = skin_model(*v.type, v.model);
  EXPECT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(Vec3)), 0);
}

TEST(WorldSkin, PerVertexCrossFadeLerpsTheTwoSkinnedSides) {
  ASSERT_TRUE(vertex_fade_soldier());
  Alerted a(vertex_fade_soldier());
  const auto v = a.w.view(a.id);
  ASSERT_EQ(v.following, "alert");
  ASSERT_TRUE(v.vertex_blend);
  const float t = v.blend_weight;
  ASSERT_GT(t, 0.4f);
  ASSERT_LT(t, 1.0f);
  std::vector<Vec3> got(size_t(v.type->mesh()->num_vertices()));
  world::SkinScratch scratch;
  ASSERT_TRUE(a.w.skin(a.id, 0.0, got, scratch));
  // Each side skinned on its own: got = (1 - t) A + t (B + o), o the positioning offset (a
  // horizontal shift of the following side), so got - ((1 - t) A + t B) is one vector t o for
  // every vertex.
  const auto A = skin_side(*v.type, v.sequence, v.frame);
  const auto B = skin_side(*v.type, v.following, v.following_frame);
  const Vec3 shift = got[0] - ((1.0f - t) * A[0] + t * B[0]);
  EXPECT_NEAR(shift.z, 0.0f, 1e-3f);
  float worst = 0.0f;
  for (size_t i = 0; i < got.size(); ++i) {
    const Vec3 r = got[i] - ((1.0f - t) * A[i] + t * B[i]) - shift;
    worst = std::max(worst, std::max(std::fabs(r.x), std::max(std::fabs(r.y), std::fabs(r.z))));
  }
  EXPECT_LT(worst, 1e-4f);  // measured 1.9e-6 (float rounding)
  // ... and it is not the joint blend: mid-blend the two differ by far more than that tolerance
  // (0.011 inches at most for this mild blend, rifle lowered -> raised).
  const auto joints = skin_model(*v.type, v.model);
  float differ = 0.0f;
  for (size_t i = 0; i < got.size(); ++i) differ = std::max(differ, glm::length(got[i] - joints[i]));
  EXPECT_GT(differ, 5e-3f);
  // Warm: the next call allocates nothing.
  AllocationCounter count;
  ASSERT_TRUE(a.w.skin(a.id, 0.0, got, scratch));
  EXPECT_EQ(count.count(), 0u);
}

TEST(WorldSkin, AfterThePerVertexBlendItIsTheModelPoseAgain) {
  Alerted a(vertex_fade_soldier());
  for (int i = 0; i < 400 && !a.w.view(a.id).following.empty(); ++i) a.w.tick(kTick);
  const auto v = a.w.view(a.id);
  ASSERT_TRUE(v.following.empty());
  EXPECT_FALSE(v.vertex_blend);
  std::vector<Vec3> got(size_t(v.type->mesh()->num_vertices()));
  world::SkinScratch scratch;
  ASSERT_TRUE(a.w.skin(a.id, 0.0, got, scratch));
  const auto want = skin_model(*v.type, v.model);
  EXPECT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(Vec3)), 0);
  // An observer whose grid falls on this tick sees the same; bad calls fail.
  std::vector<Vec3> observed(got.size());
  ASSERT_TRUE(a.w.skin(a.id, 60.0, observed, scratch));
  EXPECT_EQ(std::memcmp(got.data(), observed.data(), got.size() * sizeof(Vec3)), 0);
  std::vector<Vec3> small(3);
  EXPECT_FALSE(a.w.skin(a.id, 0.0, small, scratch));
  EXPECT_FALSE(a.w.skin(9999, 0.0, got, scratch));
}

}  // namespace
}  // namespace guff::test
