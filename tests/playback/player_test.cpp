// Playback by intermediate frames: the O(1) frame -> keyframe mapping, cycling and holding,
// adaptive timing and observers.
#include <gtest/gtest.h>

#include "guff/playback/player.h"
#include "guff/playback/sequence.h"
#include "guff/playback/timing.h"
#include "guff/tuning/plan.h"
#include "world/fixtures.h"

namespace guff::test {
namespace {

playback::Sequence chain_sequence(std::vector<int> counts, bool cycles, bool root_motion = false, float step = 2.0f) {
  auto model = build_model(make_chain_mesh(4));
  auto clip = Clip::build(chain_anim(int(counts.size()) + 1, step, 0.2f), *model->skeleton, "s");
  return playback::Sequence("s", *clip, counts, cycles, root_motion);
}

TEST(PlaybackSequence, SegmentKLastsNkPlusOneFrames) {
  const std::vector<int> counts{2, 0, 3, 1};
  const auto s = chain_sequence(counts, false);
  EXPECT_EQ(s.length(), 3 + 1 + 4 + 2);
  // Keyframe k sits at S_k; every fractional frame maps as the planner's reference does.
  EXPECT_FLOAT_EQ(s.keyframe_position(0.0), 0.0f);
  EXPECT_FLOAT_EQ(s.keyframe_position(3.0), 1.0f);
  EXPECT_FLOAT_EQ(s.keyframe_position(4.0), 2.0f);
  EXPECT_FLOAT_EQ(s.keyframe_position(8.0), 3.0f);
  EXPECT_FLOAT_EQ(s.keyframe_position(10.0), 4.0f);
  for (double p = -1.0; p <= 11.0; p += 0.125)
    EXPECT_NEAR(s.keyframe_position(p), tuning::keyframe_position(counts, p), 1e-6) << p;
}

TEST(PlaybackSequence, RootTranslationAndBoundsWithoutRoot) {
  const auto s = chain_sequence({1, 1}, false, true, 4.0f);
  EXPECT_NEAR(s.root_translation(1.0).x, 2.0f, 1e-5f);  // halfway through segment 0
  EXPECT_NEAR(s.total_delta().x, 8.0f, 1e-5f);
  // With root motion the bounds are the pose's, root removed: they stay put.
  EXPECT_NEAR(s.bounds(0.0).min.x, s.bounds(4.0).min.x, 1e-4f);
  const auto in_place = chain_sequence({1, 1}, false, false, 4.0f);
  EXPECT_NEAR(in_place.bounds(4.0).min.x - in_place.bounds(0.0).min.x, 8.0f, 1e-4f);
}

TEST(PlaybackPlayer, CyclesWrapAndCount) {
  const auto s = chain_sequence({1, 1}, true);  // L = 4
  playback::Player p;
  p.start(0, s);
  auto a = p.advance(s, 3.0, true);
  EXPECT_EQ(a.wraps, 0);
  a = p.advance(s, 2.5, true);
  EXPECT_EQ(a.wraps, 1);
  EXPECT_DOUBLE_EQ(p.frame, 1.5);
  EXPECT_EQ(p.cycles, 1);
  EXPECT_FALSE(p.ended);
  a = p.advance(s, 9.0, true);  // more than two lengths in one step
  EXPECT_EQ(a.wraps, 2);
  EXPECT_DOUBLE_EQ(p.frame, 2.5);
}

TEST(PlaybackPlayer, PlaysOnceAndHolds) {
  const auto s = chain_sequence({1, 1}, false);
  playback::Player p;
  p.start(0, s);
  EXPECT_FALSE(p.advance(s, 3.5, false).ended_now);
  EXPECT_TRUE(p.advance(s, 1.0, false).ended_now);
  EXPECT_TRUE(p.ended);
  EXPECT_DOUBLE_EQ(p.frame, 4.0);
  EXPECT_FALSE(p.advance(s, 5.0, false).ended_now);
  EXPECT_DOUBLE_EQ(p.frame, 4.0);
  EXPECT_FLOAT_EQ(p.keyframe(s), 2.0f);
}

TEST(PlaybackPlayer, RootDeltaIncludesOneTotalDeltaPerWrap) {
  const auto s = chain_sequence({1, 1}, true, true, 4.0f);  // 2 units per playback frame
  playback::Player p;
  p.start(0, s);
  float moved = 0.0f;
  for (int i = 0; i < 12; ++i) moved += p.advance(s, 0.5, true).root_delta.x;
  EXPECT_NEAR(moved, 12.0f, 1e-4f);  // 6 frames at 2 units, across a wrap
  EXPECT_EQ(p.cycles, 1);
}

TEST(PlaybackTiming, AdaptiveFactor) {
  EXPECT_DOUBLE_EQ(playback::adaptive_factor(30.0, 60.0), 0.5);
  EXPECT_DOUBLE_EQ(playback::adaptive_factor(60.0, 60.0), 1.0);
  EXPECT_DOUBLE_EQ(playback::adaptive_factor(144.0, 60.0), 1.0);  // never more frames than planned
  EXPECT_DOUBLE_EQ(playback::adaptive_factor(0.0, 60.0), 1.0);
  EXPECT_DOUBLE_EQ(playback::joined_timing(2.0, 30.0, 60.0), 1.0);
}

TEST(PlaybackTiming, ObserverGrids) {
  const playback::ObserverClock o30(30.0, 60.0), o60(60.0, 60.0), o144(144.0, 60.0);
  int64_t last30 = -1, last60 = -1, last144 = -1;
  int due30 = 0, due60 = 0, due144 = 0;
  for (int tick = 0; tick <= 120; ++tick) {
    const double clock = tick * (60.0 / 60.0);
    if (o30.due(clock, last30)) {
      ++due30;
      EXPECT_EQ(tick % 2, 0);  // every second reference frame
    }
    due60 += o60.due(clock, last60);
    due144 += o144.due(clock, last144);
  }
  EXPECT_EQ(due30, 61);
  EXPECT_EQ(due60, 121);
  EXPECT_EQ(due144, 121);  // a faster observer gets no extra in-betweens (a = 1)
  EXPECT_DOUBLE_EQ(o30.quantise(7.0), 6.0);
}

}  // namespace
}  // namespace guff::test
