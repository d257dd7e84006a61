// The four transition warnings: each triggered, and each absent when the configuration is clean.
#include "guff/tuning/transitions.h"

#include <gtest/gtest.h>

namespace guff::tuning {
namespace {

// Four points per keyframe; `spread` scales the shape (a different pose), `shift` moves it (which
// the positioning removes, so it must not count as rubber).
KeyframeShapes make_shapes(int frames, float spread, Vec3 shift = Vec3(0.0f)) {
  KeyframeShapes s;
  s.num_frames = frames;
  s.num_points = 4;
  for (int f = 0; f < frames; ++f) {
    const Vec3 move = shift * static_cast<float>(f);
    const Vec3 pts[4] = {Vec3(0, 0, 0), Vec3(spread, 0, 0), Vec3(0, spread, 0), Vec3(0, 0, 10)};
    Vec3 c(0.0f);
    for (const Vec3& p : pts) {
      s.points.push_back(p + move);
      c += p + move;
    }
    s.centroids.push_back(c / 4.0f);
  }
  return s;
}

struct Scene {
  KeyframeShapes a = make_shapes(5, 10.0f), b = make_shapes(5, 10.0f, Vec3(3, 0, 0)), far = make_shapes(5, 40.0f);
  std::vector<SequenceSpec> seqs;
  Scene() {
    // Four segments of 3 intermediate frames: length 16 playback frames each.
    seqs.push_back({"walk", {3, 3, 3, 3}, true, &a});
    seqs.push_back({"run", {3, 3, 3, 3}, true, &b});
    seqs.push_back({"crouch", {3, 3, 3, 3}, false, &far});
    seqs.push_back({"blink", {1}, false, nullptr});  // 2 playback frames
  }
  AnalysisOptions options() const {
    AnalysisOptions o;
    o.rubber_threshold = 2.0;
    o.max_jump_risk = 0.2;
    return o;
  }
  std::vector<Warning> run(std::vector<TransitionSpec> t) const { return analyze_transitions(seqs, t, options()); }
};

TransitionSpec det(int cur, int fol, long long start, long long blend) {
  TransitionSpec t;
  t.current = cur;
  t.following = fol;
  t.deterministic = true;
  t.start_frame = start;
  t.blend_frames = blend;
  return t;
}
TransitionSpec event(int cur, int fol, long long blend) {
  TransitionSpec t;
  t.current = cur;
  t.following = fol;
  t.blend_frames = blend;
  return t;
}

int count(const std::vector<Warning>& w, WarningKind k) {
  return static_cast<int>(std::count_if(w.begin(), w.end(), [&](const Warning& x) { return x.kind == k; }));
}

TEST(TuningTransitions, CleanConfigurationHasNoWarnings) {
  Scene s;
  EXPECT_TRUE(s.run({det(0, 1, 8, 8), event(1, 0, 3)}).empty());
}

TEST(TuningTransitions, RubberWhenAlignedFramesDiffer) {
  Scene s;
  auto w = s.run({det(0, 2, 8, 8)});
  ASSERT_EQ(count(w, WarningKind::kRubber), 1);
  const Warning& r = w.front();
  EXPECT_EQ(r.current, "walk");
  EXPECT_EQ(r.following, "crouch");
  EXPECT_GT(r.value, 2.0);
  EXPECT_DOUBLE_EQ(r.threshold, 2.0);
  // Centred shapes: points 1 and 2 are 30 apart, minus the centroid shift of 15/2 on two axes.
  EXPECT_NEAR(r.value, (2 * std::sqrt(22.5 * 22.5 + 7.5 * 7.5) + 2 * std::sqrt(2 * 7.5 * 7.5)) / 4, 1e-3);
  EXPECT_NE(r.message.find("\"walk\" frame"), std::string::npos) << r.message;
  EXPECT_FALSE(r.fix.empty());
  // Non-deterministic too: every start frame is as bad.
  EXPECT_EQ(count(s.run({event(2, 0, 3)}), WarningKind::kRubber), 1);
}

TEST(TuningTransitions, NoRubberForTheSamePoseMovedElsewhere) {
  Scene s;  // "run" is "walk" translated a little more every keyframe: positioning removes it
  EXPECT_EQ(count(s.run({det(0, 1, 0, 8), event(0, 1, 3)}), WarningKind::kRubber), 0);
  // A one-frame blend mixes nothing: no rubber even between different poses.
  EXPECT_EQ(count(s.run({det(0, 2, 8, 1)}), WarningKind::kRubber), 0);
}

TEST(TuningTransitions, JumpWhenTheCurrentEndsBeforeTheBlend) {
  Scene s;
  auto w = s.run({det(0, 1, 12, 8)});  // 12 + 8 > 16, current may not cycle
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].kind, WarningKind::kJump);
  EXPECT_EQ(w[0].current_frame, 16);
  EXPECT_DOUBLE_EQ(w[0].value, 4.0);
  EXPECT_NE(w[0].fix.find("start_frame to at most 8"), std::string::npos) << w[0].fix;
  EXPECT_TRUE(s.run({det(0, 1, 8, 8)}).empty());  // ends exactly with the current
  // Non-deterministic: risk = blend / (L + 1) start frames.
  auto nd = s.run({event(0, 1, 8)});  // 8 / 17 > 0.2
  ASSERT_EQ(count(nd, WarningKind::kJump), 1);
  EXPECT_NEAR(nd[0].value, 8.0 / 17.0, 1e-12);
  EXPECT_NE(nd[0].fix.find("at most 3"), std::string::npos) << nd[0].fix;
  EXPECT_EQ(count(s.run({event(0, 1, 3)}), WarningKind::kJump), 0);  // 3 / 17 < 0.2
  // The following sequence must outlast the blend too.
  auto f = s.run({det(0, 3, 8, 8)});
  ASSERT_EQ(count(f, WarningKind::kJump), 1);
  EXPECT_EQ(f[0].side, "following");
  EXPECT_EQ(f[0].following, "blink");
}

TEST(TuningTransitions, DisplaceAndBackWhenASequenceMayCycleDuringTheBlend) {
  Scene s;
  TransitionSpec t = det(0, 1, 12, 8);
  t.current_cycles = true;
  auto w = s.run({t});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].kind, WarningKind::kDisplaceAndBack);
  EXPECT_EQ(w[0].side, "current");
  EXPECT_NE(w[0].fix.find("current_cycles to false"), std::string::npos);
  // Cycling allowed but never reached: nothing to warn about.
  t.start_frame = 4;
  EXPECT_TRUE(s.run({t}).empty());
  // An event may come in the last frames of a cycling current: always possible.
  TransitionSpec e = event(0, 1, 3);
  e.current_cycles = true;
  EXPECT_EQ(count(s.run({e}), WarningKind::kDisplaceAndBack), 1);
  // The following sequence wrapping during a long blend.
  TransitionSpec f = det(0, 3, 8, 8);
  f.following_cycles = true;
  auto fw = s.run({f});
  ASSERT_EQ(count(fw, WarningKind::kDisplaceAndBack), 1);
  EXPECT_EQ(fw[0].side, "following");
}

TEST(TuningTransitions, HitAndBackWhenTheWayOutStartsDuringTheWayIn) {
  Scene s;
  TransitionSpec in = event(0, 1, 6);  // walk -> run on an event, 6 frames
  in.index = 0;
  TransitionSpec out = det(1, 0, 4, 8);  // run -> walk at run's frame 4: still blending in
  out.index = 1;
  auto w = s.run({in, out});
  ASSERT_EQ(count(w, WarningKind::kHitAndBack), 1);
  const Warning& h =
      *std::find_if(w.begin(), w.end(), [](const Warning& x) { return x.kind == WarningKind::kHitAndBack; });
  EXPECT_EQ(h.transition, 1);
  EXPECT_EQ(h.other_transition, 0);
  EXPECT_EQ(h.current, "run");
  EXPECT_EQ(h.current_frame, 4);
  EXPECT_DOUBLE_EQ(h.threshold, 6.0);
  EXPECT_NE(h.fix.find("between 6 and 8"), std::string::npos) << h.fix;
  out.start_frame = 6;  // after the way in has finished
  EXPECT_EQ(count(s.run({in, out}), WarningKind::kHitAndBack), 0);
}

TEST(TuningTransitions, OutOfRangeSpecsAreSkipped) {
  Scene s;
  EXPECT_TRUE(s.run({det(7, 0, 0, 4), det(0, -1, 0, 4)}).empty());
  EXPECT_EQ(warning_name(WarningKind::kHitAndBack), "hit_and_back");
}

}  // namespace
}  // namespace guff::tuning
