// Keyframe reduction on clips sampled from known curves, and on Bob.
#include "guff/tuning/reduce.h"

#include <gtest/gtest.h>

#include <cmath>

#include "guff/rig/model.h"
#include "guff/tuning/plan.h"
#include "support/synthetic.h"
#include "support/test_support.h"

namespace guff::tuning {
namespace {

// A chain whose joint 1 turns about Z by angle(f) and whose root translates by x(f); the other
// joints keep their rest pose.
md5::AnimFile curve_anim(int frames, float (*angle)(int), float (*x)(int)) {
  md5::AnimFile a = test::make_chain_anim(4, frames, 0.0f);
  const size_t nc = size_t(a.num_animated_components);
  for (int f = 0; f < frames; ++f) {
    float* row = a.components.data() + size_t(f) * nc;
    for (size_t c = 0; c < nc; ++c) row[c] = a.components[c];
    row[0] = a.components[0] + x(f);
    const Vec3 q = md5_from_quat(test::axis_angle(Vec3(0, 0, 1), 0.1f + angle(f)));
    row[6 + 3] = q.x;
    row[6 + 4] = q.y;
    row[6 + 5] = q.z;
  }
  return a;
}

struct Fixture {
  Model model;
  md5::AnimFile anim;
  std::shared_ptr<const Clip> clip;
};

Fixture make(const md5::AnimFile& anim) {
  Fixture f;
  auto m = build_model(test::make_chain_mesh(4), "chain");
  EXPECT_TRUE(m);
  f.model = std::move(*m);
  f.anim = anim;
  auto c = Clip::build(anim, *f.model.skeleton, "curve");
  EXPECT_TRUE(c) << c.error().to_string();
  f.clip = *c;
  return f;
}

// Independent check: plays the reduced clip with its folded plan at the playback frame of every
// original frame and measures the largest vertex error against the original.
double replay_error(const Fixture& f, PoseShaper& shaper, const KeyframeShapes& original,
                    const std::vector<int>& input_plan, const ReductionResult& r) {
  const md5::AnimFile reduced = reduced_anim(f.anim, r.kept);
  auto clip = Clip::build(reduced, *f.model.skeleton, "reduced");
  EXPECT_TRUE(clip) << clip.error().to_string();
  if (!clip) return 1e9;
  EXPECT_EQ((*clip)->num_frames(), static_cast<int>(r.kept.size()));
  std::vector<Vec3> points(size_t(shaper.num_points()));
  double worst = 0.0;
  long long at = 0;
  for (int i = 0; i < f.clip->num_frames(); ++i) {
    const double kp = keyframe_position(r.segments, static_cast<double>(at));
    shaper.shape_clip(**clip, static_cast<float>(kp), points);
    const auto ref = original.frame(i);
    for (size_t v = 0; v < points.size(); ++v) worst = std::max(worst, double(glm::length(points[v] - ref[v])));
    if (i + 1 < f.clip->num_frames()) at += input_plan[size_t(i)] + 1;
  }
  return worst;
}

float kinked_angle(int f) { return f <= 4 ? 0.05f * float(f) : 0.2f - 0.08f * float(f - 4); }
float kinked_x(int f) { return f <= 7 ? 1.5f * float(f) : 10.5f; }

TEST(TuningReduce, PiecewiseLinearMotionKeepsOnlyTheKinks) {
  const Fixture f = make(curve_anim(11, kinked_angle, kinked_x));
  PoseShaper shaper(*f.model.skeleton, f.model.mesh.get());
  const KeyframeShapes original = shape_keyframes(shaper, *f.clip);
  const std::vector<int> plan(10, 2);  // uniform timing: playback fractions = frame fractions
  const ReductionResult r = reduce_keyframes(*f.clip, shaper, original, plan, 1e-3);
  // The angle bends at frame 4, the translation stops at frame 7: those are the real keyframes.
  EXPECT_EQ(r.kept, (std::vector<int>{0, 4, 7, 10}));
  EXPECT_EQ(r.segments, (std::vector<int>{11, 8, 8}));  // 4*3-1, 3*3-1, 3*3-1: timing preserved
  EXPECT_EQ(playback_length(r.segments), playback_length(plan));
  EXPECT_LE(r.max_error, 1e-3);
  EXPECT_LT(r.bytes_after, r.bytes_before);
  EXPECT_LE(replay_error(f, shaper, original, plan, r), 1e-3);
}

float sine_angle(int f) { return 0.8f * std::sin(3.14159265f * float(f) / 20.0f); }
float no_x(int) { return 0.0f; }

TEST(TuningReduce, SmoothCurveStaysWithinToleranceAndTighterKeepsMore) {
  const Fixture f = make(curve_anim(21, sine_angle, no_x));
  PoseShaper shaper(*f.model.skeleton, f.model.mesh.get());
  const KeyframeShapes original = shape_keyframes(shaper, *f.clip);
  const std::vector<int> plan = doom_default_plan(20, 24, 60.0);  // uneven 2,1,2,1 timing
  size_t previous = 0;
  for (double tol : {0.5, 0.1, 0.02, 0.002}) {
    SCOPED_TRACE(tol);
    const ReductionResult r = reduce_keyframes(*f.clip, shaper, original, plan, tol);
    ASSERT_GE(r.kept.size(), 2u);
    EXPECT_EQ(r.kept.front(), 0);
    EXPECT_EQ(r.kept.back(), 20);
    EXPECT_LE(r.max_error, tol);
    EXPECT_EQ(playback_length(r.segments), playback_length(plan));
    EXPECT_LE(replay_error(f, shaper, original, plan, r), tol * 1.001 + 1e-5);
    EXPECT_GE(r.kept.size(), previous);  // tighter tolerance, never fewer keyframes
    previous = r.kept.size();
  }
  // Linear interpolation over h frames deviates by about a'' h^2 / 8 in angle; with a'' <= 0.8 (pi/20)^2
  // and vertices up to 20 units from joint 1, tolerance 0.5 allows spans of ~3 frames: ~8 keyframes
  // (the uneven 2,1,2,1 timing costs a little more). The tightest tolerance keeps most frames.
  EXPECT_LE(reduce_keyframes(*f.clip, shaper, original, plan, 0.5).kept.size(), 10u);
  EXPECT_GT(previous, 10u);
}

TEST(TuningReduce, DefaultToleranceIsHalfAMillimetreOfA18MetreModel) {
  EXPECT_DOUBLE_EQ(default_tolerance(1.8), 0.0005);
  EXPECT_NEAR(default_tolerance(72.0), 0.02, 1e-12);
}

TEST(TuningReduce, JointOriginsWithoutMesh) {
  const Fixture f = make(curve_anim(11, kinked_angle, kinked_x));
  PoseShaper shaper(*f.model.skeleton, nullptr);
  EXPECT_FALSE(shaper.uses_mesh());
  EXPECT_EQ(shaper.num_points(), 4);
  const KeyframeShapes original = shape_keyframes(shaper, *f.clip);
  const ReductionResult r = reduce_keyframes(*f.clip, shaper, original, std::vector<int>(10, 2), 1e-3);
  EXPECT_EQ(r.kept, (std::vector<int>{0, 4, 7, 10}));
}

TEST(TuningReduce, BobKeepsFramesWithinTolerance) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string dir = test::md5_data_dir();
  auto model = load_model(dir + "/Bob.md5mesh");
  ASSERT_TRUE(model) << model.error().to_string();
  auto anim = md5::load_anim(dir + "/Bob.md5anim");
  ASSERT_TRUE(anim);
  auto clip = Clip::build(*anim, *model->skeleton, "Bob");
  ASSERT_TRUE(clip);
  PoseShaper shaper(*model->skeleton, model->mesh.get());
  const KeyframeShapes original = shape_keyframes(shaper, **clip);
  const auto plan = doom_default_plan(139, 24, 60.0);
  const double tol = 0.2;  // ~5 mm on a 1.8 m person (Bob is ~67 units)
  const ReductionResult r = reduce_keyframes(**clip, shaper, original, plan, tol);
  std::printf("Bob at tolerance %.3g: %zu of 140 keyframes kept, max error %.4g, %lld -> %lld bytes\n", tol,
              r.kept.size(), r.max_error, r.bytes_before, r.bytes_after);
  EXPECT_LT(r.kept.size(), 140u);
  EXPECT_GT(r.kept.size(), 10u);
  EXPECT_LE(r.max_error, tol);
  EXPECT_EQ(playback_length(r.segments), playback_length(plan));
  Fixture f{*model, *anim, *clip};
  EXPECT_LE(replay_error(f, shaper, original, plan, r), tol * 1.001 + 1e-5);
}

}  // namespace
}  // namespace guff::tuning
