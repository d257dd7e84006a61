#include "guff/jobs/jobs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "guff/rig/model.h"
#include "support/alloc_counter.h"
#include "support/synthetic.h"

namespace guff {
namespace {

class JobsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto m = build_model(test::make_chain_mesh(4), "chain");
    ASSERT_TRUE(m) << m.error().to_string();
    model_ = std::move(*m);
    auto c = Clip::build(test::make_chain_anim(4, 5, 2.0f), *model_.skeleton, "anim");
    ASSERT_TRUE(c) << c.error().to_string();
    clip_ = *c;
    local_.resize(4);
    other_.resize(4);
    model_pose_.resize(4);
    palette_.resize(4);
    positions_.resize(8);
    normals_.resize(8);
  }
  Model model_;
  std::shared_ptr<const Clip> clip_;
  std::vector<Transform> local_, other_, model_pose_;
  std::vector<JointMatrix> palette_;
  std::vector<Vec3> positions_, normals_;
};

TEST_F(JobsTest, SampleAtKeyframesGivesTheKeyframes) {
  for (int f = 0; f < clip_->num_frames(); ++f) {
    ASSERT_TRUE((SampleJob{clip_.get(), static_cast<float>(f), local_}.run()));
    for (int j = 0; j < 4; ++j) {
      EXPECT_EQ(local_[size_t(j)].translation, clip_->keyframe(f)[size_t(j)].translation) << f << " " << j;
      EXPECT_LT(rotation_angle_between(local_[size_t(j)].rotation, clip_->keyframe(f)[size_t(j)].rotation), 1e-6f);
    }
  }
}

TEST_F(JobsTest, SampleBetweenKeyframesLerpsAndSlerps) {
  const float p = 2.25f;
  ASSERT_TRUE((SampleJob{clip_.get(), p, local_}.run()));
  const auto a = clip_->keyframe(2), b = clip_->keyframe(3);
  for (size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(glm::length(local_[j].translation - glm::mix(a[j].translation, b[j].translation, 0.25f)), 0.0f, 1e-5f);
    const Quat ref = slerp_reference(a[j].rotation, b[j].rotation, 0.25);
    EXPECT_LT(rotation_angle_between(local_[j].rotation, ref), 1e-5f);
  }
  // The root moves 2 units per frame: at 2.25 it is at 4.5.
  EXPECT_NEAR(local_[0].translation.x, 4.5f, 1e-5f);
  // Joint 1 turns 0.3 rad per frame from 0.1: at 2.25 it is at 0.775 rad about Z.
  EXPECT_LT(rotation_angle_between(local_[1].rotation, test::axis_angle(Vec3(0, 0, 1), 0.775f)), 2e-3f);
}

TEST_F(JobsTest, SampleClampsOutsideTheClipAndRejectsBadInput) {
  ASSERT_TRUE((SampleJob{clip_.get(), -5.0f, local_}.run()));
  EXPECT_EQ(local_[0].translation, clip_->keyframe(0)[0].translation);
  ASSERT_TRUE((SampleJob{clip_.get(), 1e9f, local_}.run()));
  EXPECT_EQ(local_[0].translation, clip_->keyframe(4)[0].translation);

  local_[0].translation = Vec3(123.0f);
  EXPECT_FALSE((SampleJob{clip_.get(), NAN, local_}.run()));
  EXPECT_EQ(local_[0].translation, Vec3(123.0f));  // untouched
  EXPECT_FALSE((SampleJob{clip_.get(), 1.0f, std::span<Transform>(local_).first(3)}.run()));
  EXPECT_FALSE((SampleJob{nullptr, 1.0f, local_}.run()));
}

TEST_F(JobsTest, SampleSingleFrameClip) {
  auto c = Clip::build(test::make_chain_anim(4, 1), *model_.skeleton);
  ASSERT_TRUE(c);
  ASSERT_TRUE((SampleJob{c->get(), 0.7f, local_}.run()));
  EXPECT_EQ(local_[2].translation, (*c)->keyframe(0)[2].translation);
}

TEST_F(JobsTest, BlendEndpointsMidpointAndAliasing) {
  SampleJob{clip_.get(), 0.0f, local_}.run();
  SampleJob{clip_.get(), 4.0f, other_}.run();
  std::vector<Transform> out(4);
  ASSERT_TRUE((BlendJob{local_, other_, 0.0f, out}.run()));
  EXPECT_EQ(out[0].translation, local_[0].translation);
  ASSERT_TRUE((BlendJob{local_, other_, 1.0f, out}.run()));
  EXPECT_NEAR(glm::length(out[0].translation - other_[0].translation), 0.0f, 1e-5f);
  ASSERT_TRUE((BlendJob{local_, other_, 0.5f, out}.run()));
  std::vector<Transform> rev(4);
  ASSERT_TRUE((BlendJob{other_, local_, 0.5f, rev}.run()));
  for (size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(glm::length(out[j].translation - rev[j].translation), 0.0f, 1e-5f);  // symmetric
    EXPECT_LT(rotation_angle_between(out[j].rotation, rev[j].rotation), 1e-5f);
    // Halfway in angle between the two rotations.
    const float whole = rotation_angle_between(local_[j].rotation, other_[j].rotation);
    EXPECT_NEAR(rotation_angle_between(local_[j].rotation, out[j].rotation), 0.5f * whole, 2e-3f);
  }
  // Output may alias an input.
  const Transform expect = out[1];
  ASSERT_TRUE((BlendJob{local_, other_, 0.5f, local_}.run()));
  EXPECT_NEAR(glm::length(local_[1].translation - expect.translation), 0.0f, 1e-6f);
}

TEST_F(JobsTest, BlendRejectsBadWeightsAndSizes) {
  std::vector<Transform> out(4);
  EXPECT_FALSE((BlendJob{local_, other_, -0.1f, out}.run()));
  EXPECT_FALSE((BlendJob{local_, other_, 1.5f, out}.run()));
  EXPECT_FALSE((BlendJob{local_, other_, NAN, out}.run()));
  EXPECT_FALSE((BlendJob{local_, std::span<const Transform>(other_).first(3), 0.5f, out}.run()));
  EXPECT_FALSE((BlendJob{local_, other_, 0.5f, std::span<Transform>(out).first(2)}.run()));
}

TEST_F(JobsTest, LocalToModelReproducesTheBindPose) {
  LocalToModelJob job;
  job.skeleton = model_.skeleton.get();
  job.local = model_.skeleton->bind_local();
  job.model = model_pose_;
  ASSERT_TRUE(job.run());
  for (size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(glm::length(model_pose_[j].translation - model_.skeleton->bind_model()[j].translation), 0.0f, 1e-4f);
    EXPECT_LT(rotation_angle_between(model_pose_[j].rotation, model_.skeleton->bind_model()[j].rotation), 1e-5f);
  }
  // A root transform moves everything rigidly.
  job.root = Transform{Vec3(100, 0, 0), Quat(1, 0, 0, 0)};
  ASSERT_TRUE(job.run());
  EXPECT_NEAR(model_pose_[3].translation.x, model_.skeleton->bind_model()[3].translation.x + 100.0f, 1e-4f);
}

TEST_F(JobsTest, LocalToModelRejectsAliasingAndShortBuffers) {
  LocalToModelJob job;
  job.skeleton = model_.skeleton.get();
  job.local = local_;
  job.model = local_;
  EXPECT_FALSE(job.run());
  job.model = std::span<Transform>(model_pose_).first(3);
  EXPECT_FALSE(job.run());
  job.skeleton = nullptr;
  EXPECT_FALSE(job.run());
}

// Doom's formula evaluated directly on the raw file, without matrices.
Vec3 doom_vertex(const md5::MeshPart& part, int v, std::span<const Transform> model) {
  Vec3 p(0.0f);
  const md5::MeshVertex& vert = part.vertices[size_t(v)];
  for (int k = 0; k < vert.weight_count; ++k) {
    const md5::MeshWeight& w = part.weights[size_t(vert.weight_start + k)];
    const Transform& j = model[size_t(w.joint)];
    p += w.bias * (j.translation + rotate(j.rotation, w.position));
  }
  return p;
}

TEST_F(JobsTest, SkinMatchesDoomsFormulaInAnAnimatedPose) {
  const auto file = test::make_chain_mesh(4);
  SampleJob{clip_.get(), 1.6f, local_}.run();
  LocalToModelJob l2m;
  l2m.skeleton = model_.skeleton.get();
  l2m.local = local_;
  l2m.model = model_pose_;
  ASSERT_TRUE(l2m.run());
  SkinJob skin;
  skin.mesh = model_.mesh.get();
  skin.model = model_pose_;
  skin.palette = palette_;
  skin.positions = positions_;
  ASSERT_TRUE(skin.run());
  for (int v = 0; v < 8; ++v)
    EXPECT_NEAR(glm::length(positions_[size_t(v)] - doom_vertex(file.meshes[0], v, model_pose_)), 0.0f, 1e-4f) << v;
}

TEST_F(JobsTest, SkinNormalsAreUnitAndPointOutOfTheBox) {
  SkinJob skin;
  skin.mesh = model_.mesh.get();
  skin.model = model_.skeleton->bind_model();
  skin.palette = palette_;
  skin.positions = positions_;
  skin.normals = normals_;
  ASSERT_TRUE(skin.run());
  const Vec3 centre = model_.mesh->bind_bounds().centre();
  for (size_t v = 0; v < 8; ++v) {
    EXPECT_NEAR(glm::length(normals_[v]), 1.0f, 1e-5f);
    EXPECT_GT(glm::dot(normals_[v], positions_[v] - centre), 0.0f) << v;  // clockwise-front winding
  }
}

TEST_F(JobsTest, SkinRejectsShortBuffers) {
  SkinJob skin;
  skin.mesh = model_.mesh.get();
  skin.model = model_.skeleton->bind_model();
  skin.palette = std::span<JointMatrix>(palette_).first(2);
  skin.positions = positions_;
  EXPECT_FALSE(skin.run());
  skin.palette = palette_;
  skin.positions = std::span<Vec3>(positions_).first(7);
  EXPECT_FALSE(skin.run());
  skin.positions = positions_;
  skin.normals = std::span<Vec3>(normals_).first(1);
  EXPECT_FALSE(skin.run());
}

// A whole frame (sample twice, blend, local -> model, skin) allocates nothing, and every job in
// the counted loop succeeds and computes what the same jobs compute outside it (so the zero is
// not the zero of jobs that rejected their inputs).
TEST_F(JobsTest, AWholeFrameAllocatesNothing) {
  constexpr int kFrames = 100;
  struct Out {
    std::vector<Transform> model;
    std::vector<Vec3> positions, normals;
  };
  std::vector<Transform> blended(4);
  LocalToModelJob l2m;
  l2m.skeleton = model_.skeleton.get();
  l2m.local = blended;
  l2m.model = model_pose_;
  SkinJob skin;
  skin.mesh = model_.mesh.get();
  skin.model = model_pose_;
  skin.palette = palette_;
  skin.positions = positions_;
  skin.normals = normals_;
  const auto frame = [&](int i) {
    const float p = 0.037f * float(i);
    bool ok = SampleJob{clip_.get(), p, local_}.run();
    ok = SampleJob{clip_.get(), 4.0f - p, other_}.run() && ok;
    ok = BlendJob{local_, other_, 0.01f * float(i), blended}.run() && ok;
    ok = l2m.run() && ok;
    return skin.run() && ok;
  };
  // The reference: the same frames, run (and stored) outside the counted region.
  std::vector<Out> want(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(frame(i)) << "reference frame " << i;
    want[size_t(i)] = {model_pose_, positions_, normals_};
  }
  // The counted run: results go into preallocated storage (the copies do not allocate).
  std::vector<Out> got(kFrames, Out{model_pose_, positions_, normals_});
  std::vector<char> ok(kFrames, 0);
  {
    test::AllocationCounter counter;
    for (int i = 0; i < kFrames; ++i) {
      ok[size_t(i)] = frame(i) ? 1 : 0;
      std::copy(model_pose_.begin(), model_pose_.end(), got[size_t(i)].model.begin());
      std::copy(positions_.begin(), positions_.end(), got[size_t(i)].positions.begin());
      std::copy(normals_.begin(), normals_.end(), got[size_t(i)].normals.begin());
    }
    EXPECT_EQ(counter.count(), 0u);
  }
  for (int i = 0; i < kFrames; ++i) {
    const size_t f = size_t(i);
    EXPECT_TRUE(ok[f]) << "frame " << i << ": a job's run() returned false";
    for (size_t j = 0; j < want[f].model.size(); ++j) {
      EXPECT_EQ(got[f].model[j].translation, want[f].model[j].translation) << i << " " << j;
      EXPECT_EQ(got[f].model[j].rotation, want[f].model[j].rotation) << i << " " << j;
    }
    for (size_t v = 0; v < want[f].positions.size(); ++v) {
      EXPECT_EQ(got[f].positions[v], want[f].positions[v]) << i << " " << v;
      EXPECT_EQ(got[f].normals[v], want[f].normals[v]) << i << " " << v;
    }
  }
  // The frames differ (the loop is not computing one pose a hundred times) and the skinned
  // positions are real numbers.
  EXPECT_NE(want.front().positions, want.back().positions);
  for (const Out& o : want)
    for (const Vec3& p : o.positions) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  // And the counter does count (so the zero above means something).
  test::AllocationCounter control;
  std::vector<int> v(10);
  asm volatile("" : : "g"(v.data()) : "memory");
  EXPECT_GE(control.count(), 1u);
}

}  // namespace
}  // namespace guff
