// Segment plans: uniformity, evolution curves, allocation, timing, Doom's default.
#include "guff/tuning/plan.h"

#include <gtest/gtest.h>

#include <numeric>

#include "guff/rig/model.h"
#include "guff/tuning/shapes.h"
#include "support/synthetic.h"

namespace guff::tuning {
namespace {

long long sum(const std::vector<int>& v) { return std::accumulate(v.begin(), v.end(), 0LL); }

// A chain clip whose only motion is the root translating along +X by the given steps (no
// rotation), so every skinned vertex moves by exactly step_k in segment k.
md5::AnimFile translation_only_anim(const std::vector<float>& steps) {
  const int frames = static_cast<int>(steps.size()) + 1;
  md5::AnimFile a = test::make_chain_anim(4, frames, 0.0f);
  const size_t nc = size_t(a.num_animated_components);
  float x = 0.0f;
  for (int f = 0; f < frames; ++f) {
    if (f > 0) x += steps[size_t(f - 1)];
    for (size_t c = 0; c < nc; ++c) a.components[size_t(f) * nc + c] = a.components[c];  // frame 0's pose
    a.components[size_t(f) * nc + 0] = a.components[0] + x;                              // root tx
  }
  return a;
}

TEST(TuningUniformity, DistancesAreSumsOfVertexDistances) {
  auto model = build_model(test::make_chain_mesh(4), "chain");
  ASSERT_TRUE(model) << model.error().to_string();
  auto clip = Clip::build(translation_only_anim({1, 3, 2, 6}), *model->skeleton, "uneven");
  ASSERT_TRUE(clip) << clip.error().to_string();
  PoseShaper shaper(*model->skeleton, model->mesh.get());
  const KeyframeShapes shapes = shape_keyframes(shaper, **clip);
  const auto d = segment_distances(shapes);
  ASSERT_EQ(d.size(), 4u);
  const double v = static_cast<double>(model->mesh->num_vertices());  // 8 corners
  EXPECT_NEAR(d[0], 1 * v, 1e-3);
  EXPECT_NEAR(d[1], 3 * v, 1e-3);
  EXPECT_NEAR(d[2], 2 * v, 1e-3);
  EXPECT_NEAR(d[3], 6 * v, 1e-3);
}

TEST(TuningUniformity, UnevenKeyframesGetCountsProportionalToSpacing) {
  auto model = build_model(test::make_chain_mesh(4), "chain");
  ASSERT_TRUE(model);
  auto clip = Clip::build(translation_only_anim({1, 3, 2, 6, 0.5f, 1.5f}), *model->skeleton, "uneven");
  ASSERT_TRUE(clip);
  PoseShaper shaper(*model->skeleton, model->mesh.get());
  const auto d = segment_distances(shape_keyframes(shaper, **clip));
  PlanRequest r;
  r.total = 28;  // spacing sums to 14: exactly 2 frames per unit of spacing
  EXPECT_EQ(make_plan(d, r, 24, 60.0), (std::vector<int>{2, 6, 4, 12, 1, 3}));
  r.total = 140;
  EXPECT_EQ(make_plan(d, r, 24, 60.0), (std::vector<int>{10, 30, 20, 60, 5, 15}));
  // A total that does not divide: still exact, each count within one of its proportional share.
  r.total = 17;
  const auto p = make_plan(d, r, 24, 60.0);
  EXPECT_EQ(sum(p), 17);
  const double spacing[] = {1, 3, 2, 6, 0.5, 1.5};
  for (size_t k = 0; k < p.size(); ++k) EXPECT_NEAR(p[k], 17.0 * spacing[k] / 14.0, 1.0) << k;
}

TEST(TuningUniformity, NormalisationAndRelation) {
  const std::vector<double> d = {2, 4, 8, 0};
  EXPECT_EQ(normalize_distances(d), (std::vector<double>{0.25, 0.5, 1.0, 0.0}));
  const auto r = relation_weights(normalize_distances(d), 2.0);
  EXPECT_DOUBLE_EQ(r[0], 0.0625);
  EXPECT_DOUBLE_EQ(r[2], 1.0);
  // A static clip: no preference, equal weights.
  EXPECT_EQ(relation_weights(normalize_distances(std::vector<double>{0, 0, 0}), 1.0), (std::vector<double>{1, 1, 1}));
  // Garbage in: no NaN out.
  const std::vector<double> bad = {-1.0, std::nan(""), 3.0};
  EXPECT_EQ(normalize_distances(bad), (std::vector<double>{0.0, 0.0, 1.0}));
}

TEST(TuningUniformity, BoundsAreRespectedAndTotalKept) {
  const std::vector<double> w = {1, 1, 1, 10};
  const auto p = allocate_counts(w, 20, 2, 6);
  EXPECT_EQ(sum(p), 20);
  for (int n : p) {
    EXPECT_GE(n, 2);
    EXPECT_LE(n, 6);
  }
  EXPECT_EQ(p[3], 6);  // pinned at max, the rest shared the remainder
  EXPECT_EQ(p, (std::vector<int>{5, 5, 4, 6}));
  // Infeasible totals are clamped to the bounds.
  EXPECT_EQ(sum(allocate_counts(w, 1000, 0, 6)), 24);
  EXPECT_EQ(sum(allocate_counts(w, 0, 1, 6)), 4);
  EXPECT_TRUE(allocate_counts({}, 10).empty());
}

TEST(TuningEvolution, CurvesAreSymmetricMonotoneAndSlowAtBothEnds) {
  for (Curve c : {Curve::kSine, Curve::kParabola, Curve::kCubic}) {
    SCOPED_TRACE(std::string(curve_name(c)));
    EXPECT_DOUBLE_EQ(curve_profile(c, 0.0), 0.0);
    EXPECT_NEAR(curve_profile(c, 1.0), 1.0, 1e-12);
    for (int i = 0; i < 100; ++i) {
      const double s0 = i / 100.0, s1 = (i + 1) / 100.0;
      EXPECT_LT(curve_profile(c, s0), curve_profile(c, s1));  // strictly increasing towards the ends
    }
    const int n = 11;
    for (int k = 0; k < n; ++k) {
      const double w = evolution_weight(c, segment_symmetric_position(k, n), 0.25);
      EXPECT_EQ(w, evolution_weight(c, segment_symmetric_position(n - 1 - k, n), 0.25));  // bit-exact mirror
      if (k < n / 2) {
        EXPECT_GT(w, evolution_weight(c, segment_symmetric_position(k + 1, n), 0.25));
      }
    }
  }
  // The three shapes differ (parabola < cubic < sine at s = 1/2).
  EXPECT_LT(curve_profile(Curve::kParabola, 0.5), curve_profile(Curve::kCubic, 0.5));
  EXPECT_LT(curve_profile(Curve::kCubic, 0.5), curve_profile(Curve::kSine, 0.5));
  EXPECT_EQ(evolution_weight(Curve::kNone, 0.3, 0.25), 1.0);
}

TEST(TuningEvolution, PlansSumToTheTotalAndAreSymmetric) {
  const std::vector<double> equal(20, 5.0);
  for (Curve c : {Curve::kSine, Curve::kParabola, Curve::kCubic}) {
    for (long long total : {40LL, 60LL, 100LL, 7LL}) {
      PlanRequest r;
      r.uniformity = false;
      r.evolution = c;
      r.total = total;
      const auto p = make_plan(equal, r, 24, 60.0);
      ASSERT_EQ(p.size(), 20u);
      EXPECT_EQ(sum(p), total);
      // Largest remainder + mirrored tie-break: symmetric whenever the remainder is even, and
      // never off by more than one frame.
      for (size_t k = 0; k < p.size(); ++k) EXPECT_LE(std::abs(p[k] - p[p.size() - 1 - k]), 1);
      if (total == 40 || total == 60 || total == 100) {
        EXPECT_GT(p.front(), p[10]) << curve_name(c);  // slow in: more frames at the ends
        EXPECT_GT(p.back(), p[9]);
        for (size_t k = 0; k < p.size(); ++k) EXPECT_EQ(p[k], p[p.size() - 1 - k]) << k;
      }
    }
  }
  PlanRequest r;
  r.uniformity = false;
  r.evolution = Curve::kCubic;
  r.total = 100;
  const auto p = make_plan(equal, r, 24, 60.0);
  for (size_t k = 0; k + 1 < 10; ++k) EXPECT_GE(p[k], p[k + 1]);  // non-increasing to the middle
}

TEST(TuningEvolution, CombinesMultiplicativelyWithUniformity) {
  const std::vector<double> d = {1, 1, 1, 1, 4, 4, 4, 4};  // second half twice... four times as far
  PlanRequest r;
  r.total = 80;
  r.evolution = Curve::kCubic;
  const auto p = make_plan(d, r, 24, 60.0);
  EXPECT_EQ(sum(p), 80);
  // Mirrored segments differ only by their distance: ratio ~4.
  EXPECT_NEAR(static_cast<double>(p[7]) / p[0], 4.0, 0.6);
  EXPECT_GT(p[0], p[3]);  // evolution still slows the start
}

TEST(TuningTiming, ScalesEveryCountAndKeepsTheTotalExact) {
  const std::vector<int> plan = {3, 0, 5, 2, 7, 1};
  for (double f : {0.0, 0.5, 1.0, 1.2, 2.0, 3.7}) {
    const auto t = apply_timing(plan, f);
    EXPECT_EQ(sum(t), static_cast<long long>(std::floor(f * 18 + 0.5))) << f;
    for (size_t k = 0; k < plan.size(); ++k) {
      EXPECT_GE(t[k], 0);
      EXPECT_LE(std::abs(t[k] - f * plan[k]), 1.0) << f << " " << k;
    }
  }
  EXPECT_EQ(apply_timing(plan, 1.0), plan);
  EXPECT_EQ(apply_timing(plan, 2.0), (std::vector<int>{6, 0, 10, 4, 14, 2}));
}

TEST(TuningDoom, DefaultCountFromFrameRate) {
  EXPECT_DOUBLE_EQ(doom_default_count(24, 60.0), 1.5);
  EXPECT_DOUBLE_EQ(doom_default_count(30, 60.0), 1.0);
  EXPECT_DOUBLE_EQ(doom_default_count(120, 60.0), 0.0);
  EXPECT_EQ(doom_default_plan(6, 24, 60.0), (std::vector<int>{2, 1, 2, 1, 2, 1}));
  EXPECT_EQ(doom_default_plan(3, 20, 60.0), (std::vector<int>{2, 2, 2}));
  // Duration kept: 139 segments at 24 fps last 139 / 24 s; at 60 fps that is 347.5 playback frames.
  EXPECT_EQ(playback_length(doom_default_plan(139, 24, 60.0)), 348);
  EXPECT_EQ(doom_default_total(139, 24, 60.0), 209);
  // No total given: uniformity uses Doom's total, so the sequence keeps its duration.
  const std::vector<double> d = {1, 2, 3, 4};
  EXPECT_EQ(sum(make_plan(d, PlanRequest{}, 24, 60.0)), doom_default_total(4, 24, 60.0));
}

TEST(TuningTiming, KeyframePositionOfPlaybackFrames) {
  const std::vector<int> plan = {1, 3};  // segment 0 lasts 2 frames, segment 1 lasts 4
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 3.0), 1.25);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 6.0), 2.0);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, 60.0), 2.0);
  EXPECT_DOUBLE_EQ(keyframe_position(plan, -3.0), 0.0);
}

TEST(TuningAnalyze, TableColumnsAreConsistent) {
  const std::vector<double> d = {5, 1, 1, 1, 1, 5};
  PlanRequest r;
  r.total = 30;
  r.evolution = Curve::kSine;
  const SegmentTable t = analyze_segments(d, r, 2.0, 24, 60.0);
  ASSERT_EQ(t.rows.size(), 6u);
  long long u = 0, s = 0, p = 0, c = 0, comb = 0;
  for (const auto& row : t.rows) {
    u += row.uniformity;
    s += row.sine;
    p += row.parabola;
    c += row.cubic;
    comb += row.combined;
    EXPECT_EQ(row.to, row.from + 1);
  }
  EXPECT_EQ(u, 30);
  EXPECT_EQ(s, 30);
  EXPECT_EQ(p, 30);
  EXPECT_EQ(c, 30);
  EXPECT_EQ(comb, 60);  // timing 2 on the sine plan
  EXPECT_EQ(t.combined_total, 60);
  EXPECT_DOUBLE_EQ(t.rows[0].normalized, 1.0);
  EXPECT_DOUBLE_EQ(t.rows[1].normalized, 0.2);
}

}  // namespace
}  // namespace guff::tuning
