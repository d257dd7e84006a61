// Transitions at playback: deterministic and non-deterministic starts, eq. 2 positioning, eq. 3
// cross-fade, the cycle flags and the four artefacts the analysis predicts, interruption vs wait.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "guff/config/assets.h"
#include "guff/jobs/jobs.h"
#include "guff/playback/transition.h"
#include "guff/world/world.h"
#include "world/fixtures.h"

namespace guff::test {
namespace {

using playback::BlendPolicy;
constexpr double kTick = 1.0 / 60.0;  // one playback frame per tick at fps_ref 60

// Two 5-keyframe sequences of 16 playback frames; "b" bends the other way.
ChainBuilder two_sequences(float root_step_a = 0.0f, bool a_cycles = true, float b_phase = 1.0f, float b_spin = -0.2f) {
  ChainBuilder b;
  b.sequence("a", chain_anim(5, root_step_a, 0.2f), {3, 3, 3, 3}, a_cycles);
  b.sequence("b", chain_anim(5, 0.0f, b_spin, b_phase), {3, 3, 3, 3}, true);
  b.sequence("c", chain_anim(5, 0.0f, 0.1f, -0.5f), {3, 3, 3, 3}, true);
  b.state("sa", {"a"});
  b.state("sb", {"b"});
  b.state("sc", {"c"});
  return b;
}

struct Sim {
  std::unique_ptr<world::World> world;
  world::CharacterId id = 0;
};

Sim start(const ChainBuilder& b, BlendPolicy policy = BlendPolicy::kInterrupt, const char* state = "sa") {
  Sim r;
  world::WorldOptions o;
  o.policy = policy;
  r.world = std::make_unique<world::World>(o);
  EXPECT_TRUE(r.world->add_type(b.build()).ok());
  world::SpawnParams p;
  p.state = state;
  r.id = *r.world->spawn("chain", p);
  return r;
}

std::vector<tuning::Warning> warnings_of(const ChainBuilder& b) {
  config::CheckReport report;
  const config::CharacterAssets assets = b.assets();
  config::analyze_character(b.c, assets, report);
  return report.warnings;
}

bool has_warning(const std::vector<tuning::Warning>& ws, tuning::WarningKind k) {
  return std::any_of(ws.begin(), ws.end(), [&](const tuning::Warning& w) { return w.kind == k; });
}

TEST(TransitionDeterministic, StartsAtTheConfiguredFrameAndBlendsOverB) {
  ChainBuilder b = two_sequences();
  b.transition("sa", "b", "sb", "done", true, 4, 10);
  Sim r = start(b);
  for (int tick = 1; tick <= 9; ++tick) {
    r.world->tick(kTick);
    EXPECT_TRUE(r.world->view(r.id).following.empty()) << tick;
  }
  r.world->tick(kTick);  // frame 10 reached
  auto v = r.world->view(r.id);
  EXPECT_EQ(v.state, "sb");
  EXPECT_EQ(v.following, "b");
  EXPECT_DOUBLE_EQ(v.frame, 10.0);
  EXPECT_DOUBLE_EQ(v.following_frame, 0.0);
  EXPECT_FLOAT_EQ(v.blend_weight, 0.0f);
  for (int j = 1; j <= 3; ++j) {
    r.world->tick(kTick);
    v = r.world->view(r.id);
    EXPECT_EQ(v.following, "b");
    EXPECT_FLOAT_EQ(v.blend_weight, float(j) / 4.0f);
    EXPECT_DOUBLE_EQ(v.frame, 10.0 + j);
  }
  r.world->tick(kTick);
  v = r.world->view(r.id);
  EXPECT_TRUE(v.following.empty());
  EXPECT_EQ(v.sequence, "b");
  EXPECT_DOUBLE_EQ(v.frame, 4.0);
}

TEST(TransitionDeterministic, FractionalTicksStartAtTheExactFrame) {
  ChainBuilder b = two_sequences();
  b.transition("sa", "b", "sb", "done", true, 4, 10);
  Sim r = start(b);
  // 0.75 frames per tick: frame 10 is crossed at 10.5, so the blend is already 0.5 frames in.
  for (int i = 0; i < 14; ++i) r.world->tick(0.75 / 60.0);
  const auto v = r.world->view(r.id);
  EXPECT_EQ(v.following, "b");
  EXPECT_NEAR(v.following_frame, 0.5, 1e-9);
  EXPECT_NEAR(v.blend_weight, 0.125f, 1e-6f);
}

TEST(TransitionNonDeterministic, StartsOnTheEventAtWhateverFrame) {
  for (int when : {3, 7, 12}) {
    ChainBuilder b = two_sequences();
    b.transition("sa", "b", "sb", "go", false, 4);
    Sim r = start(b);
    for (int i = 0; i < when; ++i) r.world->tick(kTick);
    EXPECT_TRUE(r.world->send_event(r.id, "go"));
    r.world->tick(kTick);
    const auto v = r.world->view(r.id);
    EXPECT_EQ(v.following, "b") << when;
    EXPECT_DOUBLE_EQ(v.frame, when + 1.0);
    EXPECT_EQ(v.state, "sb");
  }
}

TEST(TransitionCrossFade, JointTransformsFollowEquation3) {
  ChainBuilder b = two_sequences(3.0f, false);
  b.transition("sa", "b", "sb", "done", true, 6, 8);
  Sim r = start(b);
  const auto& type = *r.world->find_type("chain");
  const auto seqs = type.sequences();
  for (int i = 0; i < 8; ++i) r.world->tick(kTick);
  // Eq. 2 by hand: the offset puts b's horizontal centre on a's at the start frame.
  const Vec3 offset = playback::sequence_centre(seqs[0], 8.0) - playback::sequence_centre(seqs[1], 0.0);
  std::vector<Transform> pa(4), pb(4), expect(4);
  for (int j = 1; j <= 5; ++j) {
    r.world->tick(kTick);
    const auto v = r.world->view(r.id);
    SampleJob{&seqs[0].clip(), seqs[0].keyframe_position(8.0 + j), pa}.run();
    SampleJob{&seqs[1].clip(), seqs[1].keyframe_position(double(j)), pb}.run();
    pb[0].translation += offset;
    const float t = float(j) / 6.0f;
    for (size_t k = 0; k < 4; ++k) {
      expect[k].translation = (1.0f - t) * pa[k].translation + t * pb[k].translation;
      expect[k].rotation = slerp(pa[k].rotation, pb[k].rotation, t);
    }
    for (size_t k = 0; k < 4; ++k) {
      EXPECT_NEAR(glm::length(v.local[k].translation - expect[k].translation), 0.0f, 1e-4f) << j << " " << k;
      EXPECT_NEAR(rotation_angle_between(v.local[k].rotation, expect[k].rotation), 0.0f, 1e-3f) << j << " " << k;
    }
  }
}

TEST(TransitionPositioning, FollowingStartsWhereTheCharacterIs) {
  // "a" walks its root 5 units per keyframe in the pose (no root motion); "b" stands at the origin.
  ChainBuilder b = two_sequences(5.0f, false);
  b.transition("sa", "b", "sb", "done", true, 6, 12);
  Sim r = start(b);
  Vec3 before{0.0f};
  float worst_step = 0.0f;
  Vec3 last_world_root{0.0f};
  for (int tick = 1; tick <= 30; ++tick) {
    r.world->tick(kTick);
    const auto v = r.world->view(r.id);
    const Vec3 world_root = transform_point(v.world, v.model[0].translation);
    if (tick > 1) worst_step = std::max(worst_step, glm::length(world_root - last_world_root));
    last_world_root = world_root;
    if (tick == 11) before = v.bounds.centre();
    if (tick == 12) {
      // At the blend's first frame the following's (offset) centre coincides with the current's.
      ASSERT_EQ(v.following, "b");
      const Vec3 following_centre = playback::sequence_centre(v.type->sequences()[1], 0.0) +
                                    Vec3(r.world->view(r.id).local[0].translation.x, 0, 0) * 0.0f;
      (void)following_centre;
      EXPECT_LT(glm::length(Vec3(v.bounds.centre() - before) * Vec3(1, 1, 0)), 4.0f);
    }
  }
  // a's root moves 5/4 units a frame; with positioning the world-space root never jumps more.
  EXPECT_LT(worst_step, 2.0f);
  // The offset went into the world position when the blend ended (b's pose is at the origin).
  EXPECT_GT(r.world->view(r.id).world.translation.x, 10.0f);
}

TEST(TransitionPositioning, WithoutRemapTheFollowingJumpsBack) {
  // The same transition, animator level, positioning off: b starts at the origin, 15 units back.
  ChainBuilder b = two_sequences(5.0f, false);
  auto type = b.build();
  const auto seqs = type->sequences();
  for (bool positioning : {true, false}) {
    playback::Animator anim;
    anim.play(seqs, 0, 12.0);
    std::vector<Transform> last(4), frozen(4), scratch(4), pose(4);
    anim.evaluate(seqs, frozen, scratch, last);
    playback::BlendParams params;
    params.blend_frames = 6;
    params.positioning = positioning;
    ASSERT_TRUE(anim.begin(seqs, 1, params, BlendPolicy::kInterrupt, last, frozen));
    const playback::AnimatorStep step = anim.advance(seqs, 6.0);  // blend over: b alone
    ASSERT_TRUE(step.blend_finished);
    anim.evaluate(seqs, frozen, scratch, pose);
    // Where b's centre is once the folded offset moves the character (b itself stands still).
    const float moved =
        std::fabs(anim.pose_centre(seqs).x + step.folded_offset.x - playback::sequence_centre(seqs[0], 12.0).x);
    if (positioning) EXPECT_LT(moved + std::fabs(anim.current.frame - 6.0), 1.0f);
    else EXPECT_GT(moved, 10.0f);
  }
}

TEST(TransitionCrossFade, PerVertexOptionLerpsSkinnedVertices) {
  ChainBuilder b = two_sequences();
  auto type = b.build();
  const auto seqs = type->sequences();
  const Mesh& mesh = *type->mesh();
  const size_t nv = size_t(mesh.num_vertices());
  std::vector<Transform> la(4), lb(4), ma(4), mb(4);
  SampleJob{&seqs[0].clip(), 1.5f, la}.run();
  SampleJob{&seqs[1].clip(), 0.5f, lb}.run();
  LocalToModelJob{&type->skeleton(), la, ma}.run();
  LocalToModelJob{&type->skeleton(), lb, mb}.run();
  std::vector<JointMatrix> palette(4);
  std::vector<Vec3> va(nv), vb(nv), scratch(nv), out(nv);
  SkinJob{&mesh, ma, palette, va, {}}.run();
  SkinJob{&mesh, mb, palette, vb, {}}.run();
  for (float t : {0.0f, 0.3f, 1.0f}) {
    ASSERT_TRUE(playback::crossfade_vertices(mesh, ma, mb, t, palette, scratch, out));
    for (size_t i = 0; i < nv; ++i) EXPECT_NEAR(glm::length(out[i] - glm::mix(va[i], vb[i], t)), 0.0f, 1e-4f);
  }
  std::vector<Vec3> small(nv - 1);
  EXPECT_FALSE(playback::crossfade_vertices(mesh, ma, mb, 0.5f, palette, scratch, small));
}

// ---- the four artefacts: warned -> seen at playback; fixed -> gone ----------------------------

// Largest change of velocity of any joint (world space, second difference per tick) over ticks
// after `from`: a blend that moves smoothly keeps it small, a sudden jump makes it large.
float worst_kink(Sim& r, int ticks, int from) {
  std::vector<std::vector<Vec3>> track;
  for (int tick = 1; tick <= ticks; ++tick) {
    r.world->tick(kTick);
    const auto v = r.world->view(r.id);
    std::vector<Vec3> now;
    for (const Transform& m : v.model) now.push_back(transform_point(v.world, m.translation));
    track.push_back(now);
  }
  float worst = 0.0f;
  for (size_t i = size_t(from) + 1; i + 1 < track.size(); ++i)
    for (size_t k = 0; k < track[i].size(); ++k)
      worst = std::max(worst, glm::length(track[i + 1][k] - 2.0f * track[i][k] + track[i - 1][k]));
  return worst;
}

TEST(TransitionArtefacts, JumpWhenTheCurrentEndsBeforeTheBlend) {
  ChainBuilder warned = two_sequences(0.0f, false, 0.8f);
  warned.transition("sa", "b", "sb", "done", true, 8, 12);  // 12 + 8 > 16, may not cycle
  ASSERT_TRUE(has_warning(warnings_of(warned), tuning::WarningKind::kJump));
  ChainBuilder fixed = two_sequences(0.0f, false, 0.8f);
  fixed.transition("sa", "b", "sb", "done", true, 8, 8);  // ends exactly with a
  EXPECT_FALSE(has_warning(warnings_of(fixed), tuning::WarningKind::kJump));

  Sim rw = start(warned), rf = start(fixed);
  // (20 ticks: before b's own wrap, b does not loop either.)
  const float jump = worst_kink(rw, 20, 13);
  const float smooth = worst_kink(rf, 20, 13);
  EXPECT_GT(jump, 2.0f * smooth) << "jump " << jump << " smooth " << smooth;
  // And the blend really was cut at a's end: 4 of its 8 frames.
  Sim again = start(warned);
  int blending = 0;
  for (int i = 0; i < 24; ++i) {
    again.world->tick(kTick);
    blending += !again.world->view(again.id).following.empty();
  }
  EXPECT_EQ(blending, 4);
}

TEST(TransitionArtefacts, DisplaceAndBackWhenTheCurrentMayCycle) {
  // a moves its root 4 units per keyframe in the pose and does not loop (last != first).
  ChainBuilder warned = two_sequences(4.0f, false);
  warned.transition("sa", "b", "sb", "done", true, 8, 12).set_current_cycles(true);
  ASSERT_TRUE(has_warning(warnings_of(warned), tuning::WarningKind::kDisplaceAndBack));
  ChainBuilder fixed = two_sequences(4.0f, false);
  fixed.transition("sa", "b", "sb", "done", true, 8, 8);
  EXPECT_FALSE(has_warning(warnings_of(fixed), tuning::WarningKind::kDisplaceAndBack));

  const auto root_track = [](const ChainBuilder& b) {
    Sim r = start(b);
    std::vector<float> x;
    for (int i = 0; i < 24; ++i) {
      r.world->tick(kTick);
      const auto v = r.world->view(r.id);
      x.push_back(transform_point(v.world, v.model[0].translation).x);
    }
    return x;
  };
  const auto w = root_track(warned), f = root_track(fixed);
  float worst_back_w = 0.0f, worst_back_f = 0.0f;
  for (size_t i = 1; i < w.size(); ++i) {
    worst_back_w = std::min(worst_back_w, w[i] - w[i - 1]);
    worst_back_f = std::min(worst_back_f, f[i] - f[i - 1]);
  }
  // Warned: when a wraps (frame 16) the root snaps back by (1 - t) of a's 16 units...
  EXPECT_LT(worst_back_w, -4.0f);
  // ...and comes back as t grows: the blend ends where the following is (the world position).
  const float lowest = *std::min_element(w.begin() + 12, w.end());
  EXPECT_GT(w.back() - lowest, 4.0f);
  // Fixed: only the gentle return of blending a moving root into a standing one.
  EXPECT_GT(worst_back_f, -1.5f);
}

TEST(TransitionArtefacts, RubberWhenAlignedFramesDiffer) {
  // Rubber: the mid-blend pose resembles neither aligned frame.
  const auto mid_blend_gap = [](const ChainBuilder& b) {
    Sim r = start(b);
    for (int i = 0; i < 10; ++i) r.world->tick(kTick);  // blend from frame 6, 8 frames: middle at 10
    const auto v = r.world->view(r.id);
    const auto seqs = v.type->sequences();
    std::vector<Transform> la(4), lb(4), ma(4), mb(4);
    SampleJob{&seqs[0].clip(), seqs[0].keyframe_position(10.0), la}.run();
    SampleJob{&seqs[1].clip(), seqs[1].keyframe_position(4.0), lb}.run();
    LocalToModelJob{&v.type->skeleton(), la, ma}.run();
    LocalToModelJob{&v.type->skeleton(), lb, mb}.run();
    // Centred shapes (positioning aside), as the analysis compares them.
    const auto centred = [](std::span<const Transform> p) {
      Vec3 c(0.0f);
      for (const auto& x : p) c += x.translation;
      c /= float(p.size());
      std::vector<Transform> out(p.begin(), p.end());
      for (auto& x : out) x.translation -= c;
      return out;
    };
    const auto blended = centred(v.model), a = centred(ma), bb = centred(mb);
    return std::min(max_joint_distance(blended, a), max_joint_distance(blended, bb));
  };
  ChainBuilder warned = two_sequences(0.0f, true, 3.0f);  // b bent far the other way
  warned.c.mutable_analysis()->set_rubber_threshold(2.0);
  warned.transition("sa", "b", "sb", "done", true, 8, 6);
  ASSERT_TRUE(has_warning(warnings_of(warned), tuning::WarningKind::kRubber));
  ChainBuilder fixed = two_sequences(0.0f, true, 0.3f, 0.2f);  // b's frame j is a's frame 6 + j
  fixed.c.mutable_analysis()->set_rubber_threshold(2.0);
  fixed.transition("sa", "b", "sb", "done", true, 8, 6);
  EXPECT_FALSE(has_warning(warnings_of(fixed), tuning::WarningKind::kRubber));
  const float gap_w = mid_blend_gap(warned), gap_f = mid_blend_gap(fixed);
  EXPECT_GT(gap_w, 5.0f);
  EXPECT_LT(gap_f, 2.0f);
}

TEST(TransitionArtefacts, HitAndBackWhenTheExitStartsInsideTheEntryBlend) {
  // sa -> sb on an event (6-frame blend); sb -> sa at b's frame 3 (inside that blend) or 8.
  const auto build = [](int exit_frame) {
    ChainBuilder b = two_sequences();
    b.transition("sa", "b", "sb", "go", false, 6);
    b.transition("sb", "a", "sa", "done", true, 4, exit_frame);
    return b;
  };
  ASSERT_TRUE(has_warning(warnings_of(build(3)), tuning::WarningKind::kHitAndBack));
  EXPECT_FALSE(has_warning(warnings_of(build(8)), tuning::WarningKind::kHitAndBack));
  // Frames of b played before the exit blend starts, and b's completed cycles then.
  const auto exit_at = [](const ChainBuilder& b, BlendPolicy policy) {
    Sim r = start(b, policy);
    r.world->send_event(r.id, "go");
    for (int i = 1; i <= 60; ++i) {
      r.world->tick(kTick);
      const auto v = r.world->view(r.id);
      if (v.following == "a") return i - 1;  // b started at tick 1
    }
    return -1;
  };
  // The paper's behaviour (wait): the exit cannot start while the entry blend runs, so b cycles
  // once more (16 frames) first: the hit and back.
  EXPECT_EQ(exit_at(build(3), BlendPolicy::kWait), 16 + 3);
  EXPECT_EQ(exit_at(build(8), BlendPolicy::kWait), 8);
  // Interruption (the default) starts it on time from the blended pose.
  EXPECT_EQ(exit_at(build(3), BlendPolicy::kInterrupt), 3);
}

// ---- a transition requested during a blend -------------------------------------------------

TEST(TransitionDuringBlend, InterruptBlendsFromTheCurrentBlendedPose) {
  ChainBuilder b = two_sequences();
  b.transition("sa", "b", "sb", "go", false, 8);
  b.transition("sb", "c", "sc", "next", false, 8);
  Sim r = start(b);
  r.world->send_event(r.id, "go");
  for (int i = 0; i < 4; ++i) r.world->tick(kTick);
  const std::vector<Transform> before(r.world->view(r.id).local.begin(), r.world->view(r.id).local.end());
  EXPECT_FLOAT_EQ(r.world->view(r.id).blend_weight, 3.0f / 8.0f);
  r.world->send_event(r.id, "next");
  r.world->tick(kTick);
  const auto v = r.world->view(r.id);
  EXPECT_EQ(v.following, "c");
  EXPECT_EQ(v.state, "sc");
  EXPECT_FLOAT_EQ(v.blend_weight, 0.0f);
  // t = 0: exactly the frozen blended pose.
  for (size_t k = 0; k < 4; ++k) EXPECT_LT(glm::length(v.local[k].translation - before[k].translation), 1e-5f);
  for (int i = 0; i < 8; ++i) r.world->tick(kTick);
  EXPECT_EQ(r.world->view(r.id).sequence, "c");
  EXPECT_TRUE(r.world->view(r.id).following.empty());
}

TEST(TransitionDuringBlend, WaitStartsTheRequestWhenTheBlendEnds) {
  ChainBuilder b = two_sequences();
  b.transition("sa", "b", "sb", "go", false, 8);
  b.transition("sb", "c", "sc", "next", false, 8);
  Sim r = start(b, BlendPolicy::kWait);
  r.world->send_event(r.id, "go");
  for (int i = 0; i < 4; ++i) r.world->tick(kTick);
  r.world->send_event(r.id, "next");
  for (int tick = 5; tick <= 8; ++tick) {
    r.world->tick(kTick);
    const auto v = r.world->view(r.id);
    EXPECT_EQ(v.state, "sb") << tick;
    EXPECT_EQ(v.following, "b") << tick;
  }
  // The blend into b finishes on tick 9 (it began on tick 1, 8 frames); the waiting request
  // starts on that tick, from b alone.
  r.world->tick(kTick);
  const auto w = r.world->view(r.id);
  EXPECT_EQ(w.sequence, "b");
  EXPECT_EQ(w.following, "c");
  EXPECT_EQ(w.state, "sc");
}

}  // namespace
}  // namespace guff::test
