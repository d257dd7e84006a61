// guff::client::Interpolator and ServerClock (guff/client/interpolator.h) on hand-made frames of a
// 3-joint chain: where between two frames a sample lies and what it is (shortest arc across the
// quantized format's sign flips, heading across +-pi), extrapolation and holding, discontinuities,
// the clock estimate under jitter, late bursts, stalls, a grown delay, restarts and time jumps,
// forgetting, the character cap, malformed input, and no allocation once warm.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <set>
#include <thread>
#include <vector>

#include "guff/client/interpolator.h"
#include "guff/client/pose.h"
#include "guff/wire/pose_codec.h"
#include "support/alloc_counter.h"

namespace guff::client {
namespace {

using guff::v1::PoseFormat;

constexpr double kFps = 30.0;
constexpr double kInterval = 1.0 / kFps;
constexpr int64_t kBase = 5'000'000'000;  // the local steady clock at server time 0 (5 s)

Quat about_z(float angle) { return Quat(std::cos(0.5f * angle), 0.0f, 0.0f, std::sin(0.5f * angle)); }

std::shared_ptr<const TypeTable> chain_types() {
  guff::v1::ListTypesReply reply;
  auto* t = reply.add_types();
  t->set_name("chain");
  t->set_fps_ref(60.0);
  for (int j = 0; j < 3; ++j) {
    t->add_joint_names("j" + std::to_string(j));
    t->add_parents(j - 1);
    for (float f : {j == 0 ? 0.0f : 10.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 1.0f}) t->add_bind_local(f);
  }
  for (const char* s : {"idle", "walk"}) {
    t->add_states(s);
    t->add_sequences(s);
  }
  auto table = TypeTable::build(reply);
  EXPECT_TRUE(table.ok());
  return std::make_shared<const TypeTable>(*table);
}

// One character of a hand-made frame: joint j turns by angle * (j + 1) about Z; joint 1 moves
// along Y by `angle` (so translations interpolate too).
struct Char {
  uint32_t id = 1;
  float angle = 0.0f;
  Vec3 position{0.0f};
  float heading = 0.0f;
  uint32_t state = 0, sequence = 0;
  PoseFormat format = guff::v1::POSE_LOCAL_F32;
  bool negate = false;  // send -q (the same rotation)
};

std::vector<Transform> pose_of(float angle, bool negate = false) {
  std::vector<Transform> p(3);
  for (int j = 0; j < 3; ++j) {
    p[size_t(j)].translation = Vec3(j == 0 ? 0.0f : 10.0f, j == 1 ? angle : 0.0f, 0.0f);
    p[size_t(j)].rotation = about_z(angle * float(j + 1)) * (negate ? -1.0f : 1.0f);
  }
  return p;
}

guff::v1::Frame make_frame(double server_time, const std::vector<Char>& chars, double fps = kFps) {
  static const std::shared_ptr<const TypeTable> types = chain_types();
  guff::v1::Frame f;
  f.set_server_time(server_time);
  f.set_fps(fps);
  for (const Char& c : chars) {
    auto* cf = f.add_characters();
    cf->set_id(c.id);
    cf->set_type_index(0);
    cf->set_state_index(c.state);
    cf->set_sequence_index(c.sequence);
    cf->set_clock(server_time * 60.0);
    cf->set_frame(server_time * 60.0);
    cf->mutable_position()->set_x(c.position.x);
    cf->mutable_position()->set_y(c.position.y);
    cf->mutable_position()->set_z(c.position.z);
    cf->set_heading(c.heading);
    cf->set_format(c.format);
    cf->set_following_index(-1);
    const std::vector<Transform> local = pose_of(c.angle, c.negate);
    std::string* pose = cf->mutable_pose();
    switch (c.format) {
      case guff::v1::POSE_LOCAL_F32: net::encode_joints_f32(local, *pose); break;
      case guff::v1::POSE_JOINTS_QUANTIZED: net::encode_joints_quantized(local, types->at(0)->bind_local, *pose); break;
      case guff::v1::POSE_MODEL_F32: {
        std::vector<Transform> model(3);
        local_to_model(types->at(0)->parents, local, model);
        net::encode_joints_f32(model, *pose);
        break;
      }
      default: break;
    }
  }
  return f;
}

int64_t ns(double seconds) { return kBase + static_cast<int64_t>(std::llround(seconds * 1e9)); }

// The expected rotation of joint j at angle a.
float joint_error(const CharacterPose& p, float angle) {
  float e = 0.0f;
  for (int j = 0; j < 3; ++j)
    e = std::max(e, rotation_angle_between(p.local[size_t(j)].rotation, about_z(angle * float(j + 1))));
  return e;
}

TEST(Interpolator, HalfWayBetweenTwoFrames) {
  Interpolator in(chain_types());
  // Constant latency 50 ms: received at local kBase + t + 0.05 s.
  in.push(make_frame(1.0, {{.angle = 0.0f, .position = Vec3(0.0f), .heading = 0.2f}}), ns(1.05));
  in.push(make_frame(1.0 + kInterval, {{.angle = 0.3f, .position = Vec3(3.0f, 0.0f, 0.0f), .heading = 0.4f}}),
          ns(1.05 + kInterval));
  CharacterPose p;
  SampleInfo info;
  ASSERT_TRUE(in.sample_at(1, 1.0 + 0.5 * kInterval, p, &info));
  EXPECT_TRUE(p.has_pose);
  EXPECT_LT(joint_error(p, 0.15f), 2e-6f);
  EXPECT_NEAR(p.local[1].translation.y, 0.15f, 1e-6f);
  EXPECT_NEAR(p.position.x, 1.5f, 1e-6f);
  EXPECT_NEAR(p.heading, 0.3f, 1e-6f);
  EXPECT_NEAR(p.clock, (1.0 + 0.5 * kInterval) * 60.0, 1e-9);
  EXPECT_FLOAT_EQ(info.t, 0.5f);
  EXPECT_FALSE(info.extrapolated || info.clamped || info.state_changed || info.sequence_changed);
  EXPECT_EQ(info.frames, 2);
  EXPECT_EQ(info.from_time, 1.0);
  EXPECT_EQ(info.to_time, 1.0 + kInterval);
  // The render clock: the estimate is server_time - receive time (the first frame's origin), the
  // delay two intervals. Rendering at local 1.05 + 2.5 intervals samples server 1 + 0.5 interval.
  EXPECT_NEAR(in.stats().delay, 2.0 * kInterval, 1e-12);
  EXPECT_NEAR(in.server_time_at(ns(1.05 + 2.5 * kInterval)), 1.0 + 0.5 * kInterval, 1e-9);
  CharacterPose q;
  ASSERT_TRUE(in.sample(1, ns(1.05 + 2.5 * kInterval), q, &info));
  EXPECT_LT(joint_error(q, 0.15f), 2e-6f);
  EXPECT_FALSE(in.sample(2, ns(1.1), q));  // unknown id
  EXPECT_EQ(CharacterPose{}.world().rotation, Quat(1.0f, 0.0f, 0.0f, 0.0f));
  EXPECT_LT(rotation_angle_between(p.world().rotation, about_z(0.3f)), 1e-6f);
}

// The quantized format rebuilds the dropped component as positive: q_a = (0, 0, 0.6, -0.8) (w largest,
// negative: sent negated) and q_b = (0, 0, 0.8, -0.6) (z largest, positive: sent as is) are 0.41 rad
// apart but arrive with a negative dot product. The sample must take the short arc.
TEST(Interpolator, ShortestArcAcrossTheQuantizedSignFlip) {
  const std::shared_ptr<const TypeTable> types = chain_types();
  const Quat qa(-0.8f, 0.0f, 0.0f, 0.6f), qb(-0.6f, 0.0f, 0.0f, 0.8f);
  guff::v1::Frame fa = make_frame(1.0, {{.format = guff::v1::POSE_JOINTS_QUANTIZED}});
  guff::v1::Frame fb = make_frame(1.0 + kInterval, {{.format = guff::v1::POSE_JOINTS_QUANTIZED}});
  std::vector<Transform> pa = pose_of(0.0f), pb = pose_of(0.0f);
  for (auto& j : pa) j.rotation = qa;
  for (auto& j : pb) j.rotation = qb;
  fa.mutable_characters(0)->clear_pose();
  fb.mutable_characters(0)->clear_pose();
  net::encode_joints_quantized(pa, types->at(0)->bind_local, *fa.mutable_characters(0)->mutable_pose());
  net::encode_joints_quantized(pb, types->at(0)->bind_local, *fb.mutable_characters(0)->mutable_pose());
  std::vector<Transform> da(3), db(3);
  ASSERT_EQ(decode_local(*types->at(0), fa.characters(0), da), DecodeStatus::kOk);
  ASSERT_EQ(decode_local(*types->at(0), fb.characters(0), db), DecodeStatus::kOk);
  ASSERT_LT(glm::dot(da[0].rotation, db[0].rotation), 0.0f) << "the case must hold opposite signs";
  Interpolator in(types);
  in.push(fa, ns(1.05));
  in.push(fb, ns(1.05 + kInterval));
  CharacterPose p;
  for (double u : {0.25, 0.5, 0.75}) {
    ASSERT_TRUE(in.sample_at(1, 1.0 + u * kInterval, p));
    const Quat want = slerp_reference(qa, qb, u);
    EXPECT_LE(rotation_angle_between(p.local[0].rotation, want), net::kMaxRotationError) << u;
  }
  // The float formats send the server's signs: the same with -q in one frame.
  Interpolator f(types);
  f.push(make_frame(1.0, {{.angle = 0.0f}}), ns(1.05));
  f.push(make_frame(1.0 + kInterval, {{.angle = 0.3f, .negate = true}}), ns(1.05 + kInterval));
  ASSERT_TRUE(f.sample_at(1, 1.0 + 0.5 * kInterval, p));
  EXPECT_LT(joint_error(p, 0.15f), 2e-6f);
}

TEST(Interpolator, ExtrapolatesAtMostOneIntervalThenHolds) {
  Interpolator in(chain_types());
  in.push(make_frame(1.0, {{.angle = 0.0f, .position = Vec3(0.0f), .heading = 0.0f}}), ns(1.05));
  CharacterPose p;
  SampleInfo info;
  // A lone frame: held, whatever the time.
  ASSERT_TRUE(in.sample_at(1, 1.2, p, &info));
  EXPECT_TRUE(info.clamped);
  EXPECT_FALSE(info.extrapolated);
  EXPECT_LT(joint_error(p, 0.0f), 1e-6f);
  in.push(make_frame(1.0 + kInterval, {{.angle = 0.3f, .position = Vec3(3.0f, 0.0f, 0.0f), .heading = 0.1f}}),
          ns(1.05 + kInterval));
  ASSERT_TRUE(in.sample_at(1, 1.0 + 1.5 * kInterval, p, &info));
  EXPECT_TRUE(info.extrapolated);
  EXPECT_FALSE(info.clamped);
  EXPECT_FLOAT_EQ(info.t, 1.5f);
  EXPECT_LT(joint_error(p, 0.45f), 1e-5f);
  EXPECT_NEAR(p.local[1].translation.y, 0.45f, 1e-6f);
  EXPECT_NEAR(p.position.x, 4.5f, 1e-5f);
  EXPECT_NEAR(p.heading, 0.15f, 1e-6f);
  // Up to one interval past the newest frame it is extrapolated; further, held there.
  ASSERT_TRUE(in.sample_at(1, 1.0 + 1.999 * kInterval, p, &info));
  EXPECT_TRUE(info.extrapolated);
  EXPECT_LT(joint_error(p, 0.3f + 0.3f * 0.999f), 1e-5f);
  for (double late : {2.5, 10.0, 1000.0}) {
    ASSERT_TRUE(in.sample_at(1, 1.0 + late * kInterval, p, &info));
    EXPECT_TRUE(info.clamped) << late;
    EXPECT_FALSE(info.extrapolated) << late;
    EXPECT_FLOAT_EQ(info.t, 2.0f);
    EXPECT_LT(joint_error(p, 0.6f), 1e-5f) << late;
    EXPECT_NEAR(p.position.x, 6.0f, 1e-5f);
  }
  // Before the oldest frame: the oldest, held.
  ASSERT_TRUE(in.sample_at(1, 0.5, p, &info));
  EXPECT_TRUE(info.clamped);
  EXPECT_LT(joint_error(p, 0.0f), 1e-6f);
  ASSERT_TRUE(in.sample_at(1, 1.0, p, &info));  // exactly on it: not clamped
  EXPECT_FALSE(info.clamped || info.extrapolated);
  // No extrapolation allowed: the newest frame is held at once.
  InterpolatorOptions o;
  o.max_extrapolation_frames = 0.0;
  Interpolator none(chain_types(), o);
  none.push(make_frame(1.0, {{.angle = 0.0f}}), ns(1.05));
  none.push(make_frame(1.0 + kInterval, {{.angle = 0.3f}}), ns(1.05 + kInterval));
  ASSERT_TRUE(none.sample_at(1, 1.0 + 1.5 * kInterval, p, &info));
  EXPECT_TRUE(info.clamped);
  EXPECT_FALSE(info.extrapolated);
  EXPECT_LT(joint_error(p, 0.3f), 1e-6f);
}

TEST(Interpolator, HeadingTurnsTheShortWayAcrossPi) {
  Interpolator in(chain_types());
  in.push(make_frame(1.0, {{.heading = 3.0f}}), ns(1.05));
  in.push(make_frame(1.0 + kInterval, {{.heading = -3.0f}}), ns(1.05 + kInterval));
  CharacterPose p;
  ASSERT_TRUE(in.sample_at(1, 1.0 + 0.5 * kInterval, p));
  // Half of the 0.283 rad turn through pi, not half of the 6 rad turn through 0.
  EXPECT_NEAR(std::cos(p.heading), std::cos(3.14159265f), 1e-6f);
  EXPECT_NEAR(std::sin(p.heading), 0.0f, 1e-5f);
}

TEST(Interpolator, AStateChangeIsReportedAndTheJointsStillInterpolate) {
  Interpolator in(chain_types());
  in.push(make_frame(1.0, {{.angle = 0.0f, .state = 0, .sequence = 0}}), ns(1.05));
  in.push(make_frame(1.0 + kInterval, {{.angle = 0.3f, .state = 1, .sequence = 1}}), ns(1.05 + kInterval));
  CharacterPose p;
  SampleInfo info;
  ASSERT_TRUE(in.sample_at(1, 1.0 + 0.25 * kInterval, p, &info));
  EXPECT_TRUE(info.state_changed && info.sequence_changed);
  EXPECT_LT(joint_error(p, 0.075f), 2e-6f);
  EXPECT_EQ(p.state_index, 0u);  // the frame at or before the sampled time
  ASSERT_TRUE(in.sample_at(1, 1.0 + kInterval, p, &info));
  EXPECT_EQ(p.state_index, 1u);
  EXPECT_EQ(p.sequence_index, 1u);
}

// ---- the clock ---------------------------------------------------------------------------------------
// A deterministic jitter in [0, j) seconds.
struct Jitter {
  uint64_t state = 0x9e3779b97f4a7c15ull;
  double operator()(double j) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return j * static_cast<double>(state >> 11) * 0x1p-53;
  }
};

TEST(ServerClock, FollowsTheMinimumDelayUnderJitter) {
  ServerClock clock;
  Jitter jitter;
  const double latency = 0.05, j = 0.008, truth = -latency;  // local = server + latency + jitter
  for (int k = 0; k < 900; ++k) {
    const double s = k * kInterval;
    EXPECT_NE(clock.observe(s, s + latency + jitter(j)), ServerClock::Update::kReset);
    if (k < 30) continue;
    EXPECT_LE(clock.offset(), truth + 1e-12) << k;
    EXPECT_GE(clock.offset(), truth - j) << k;
  }
  EXPECT_EQ(clock.resets(), 0);
}

TEST(ServerClock, LateBurstsAndStallsDoNotMoveIt) {
  ServerClock clock;
  Jitter jitter;
  int k = 0;
  const auto steady = [&](int frames, double latency) {
    for (int n = 0; n < frames; ++n, ++k) clock.observe(k * kInterval, k * kInterval + latency + jitter(0.004));
  };
  steady(300, 0.05);
  const double before = clock.offset();
  // Ten frames held up 300 ms, arriving together.
  const double burst_at = k * kInterval + 0.05 + 0.3;
  for (int n = 0; n < 10; ++n, ++k) EXPECT_EQ(clock.observe(k * kInterval, burst_at), ServerClock::Update::kTracked);
  steady(60, 0.05);
  EXPECT_NEAR(clock.offset(), before, 0.004);
  // A 2 s stall, then 60 frames (2 s of server time) in 100 ms, the last on time.
  const double resume = (k + 59) * kInterval + 0.05 - 0.1;  // the last of them on time
  for (int n = 0; n < 60; ++n, ++k) clock.observe(k * kInterval, resume + n * (0.1 / 60));
  steady(60, 0.05);
  EXPECT_NEAR(clock.offset(), before, 0.004);
  EXPECT_EQ(clock.resets(), 0);
}

TEST(ServerClock, AGrownDelayIsFollowedAfterOneWindow) {
  ServerClock clock;
  Jitter jitter;
  int k = 0;
  for (; k < 300; ++k) clock.observe(k * kInterval, k * kInterval + 0.05 + jitter(0.004));
  // The route changes: 100 ms more, for good. The estimate stays until a window (1 s) of slower
  // frames proves it, then follows: at the 31st slower frame (30 intervals after the first).
  int followed_after = -1;
  for (int n = 0; n < 150; ++n, ++k) {
    clock.observe(k * kInterval, k * kInterval + 0.15 + jitter(0.004));
    if (followed_after < 0 && clock.offset() < -0.14) followed_after = n;
  }
  EXPECT_GE(followed_after, 29);  // not before a window (the jitter may shorten it by 4 ms)
  EXPECT_LE(followed_after, 31);
  EXPECT_LE(clock.offset(), -0.15 + 1e-12);
  EXPECT_GE(clock.offset(), -0.15 - 0.004);
  EXPECT_EQ(clock.resets(), 0);
}

TEST(ServerClock, RestartsAndTimeJumpsReset) {
  ServerClock clock;
  EXPECT_EQ(clock.observe(100.0, 10.0), ServerClock::Update::kFirst);
  EXPECT_EQ(clock.observe(100.0 + kInterval, 10.0 + kInterval), ServerClock::Update::kTracked);
  // The server restarted: its world time is back near 0.
  EXPECT_EQ(clock.observe(0.5, 11.0), ServerClock::Update::kReset);
  EXPECT_NEAR(clock.offset(), 0.5 - 11.0, 1e-12);
  // Its world time jumped ahead by 10 s (more than reset_seconds beyond any delay saving).
  EXPECT_EQ(clock.observe(10.6, 11.1), ServerClock::Update::kReset);
  EXPECT_EQ(clock.resets(), 2);
  // Within reset_seconds a faster frame is just a faster frame.
  EXPECT_EQ(clock.observe(10.6 + kInterval + 0.2, 11.1 + kInterval), ServerClock::Update::kTracked);
  EXPECT_NEAR(clock.offset(), 10.6 + 0.2 - 11.1, 1e-12);
}

TEST(Interpolator, ARestartForgetsEveryCharacter) {
  Interpolator in(chain_types());
  in.push(make_frame(100.0, {{.id = 1}, {.id = 2}}), ns(1.0));
  in.push(make_frame(100.0 + kInterval, {{.id = 1}, {.id = 2}}), ns(1.0 + kInterval));
  const PushResult r = in.push(make_frame(0.1, {{.id = 1}}), ns(1.2));
  EXPECT_TRUE(r.clock_reset);
  std::vector<uint32_t> ids;
  in.ids(ids);
  EXPECT_EQ(ids, std::vector<uint32_t>{1});
  CharacterPose p;
  SampleInfo info;
  ASSERT_TRUE(in.sample_at(1, 0.1, p, &info));
  EXPECT_EQ(info.frames, 1);
  EXPECT_EQ(in.stats().clock_resets, 1);
}

// ---- bookkeeping -----------------------------------------------------------------------------------
TEST(Interpolator, AbsentCharactersAreHeldThenForgotten) {
  Interpolator in(chain_types());  // forget_after 2 s
  double t = 1.0;
  for (int k = 0; k < 10; ++k, t += kInterval) in.push(make_frame(t, {{.id = 1}, {.id = 2, .angle = 0.5f}}), ns(t));
  const double last_two = t - kInterval;
  CharacterPose p;
  SampleInfo info;
  for (; t < last_two + 2.0 - 1e-9; t += kInterval) {
    in.push(make_frame(t, {{.id = 1}}), ns(t));
    ASSERT_TRUE(in.sample_at(2, t, p, &info));
    if (t - last_two > 1.5 * kInterval) {
      EXPECT_TRUE(info.clamped);  // (extrapolated before: it stood still)
    }
    EXPECT_LT(joint_error(p, 0.5f), 1e-6f);
  }
  in.push(make_frame(last_two + 2.0 + 0.01, {{.id = 1}}), ns(last_two + 2.01));
  EXPECT_FALSE(in.sample_at(2, t, p));
  EXPECT_TRUE(in.sample_at(1, t, p));
  EXPECT_EQ(in.stats().forgotten, 1u);
  EXPECT_EQ(in.stats().characters, 1u);
}

TEST(Interpolator, TheCapEvictsTheCharacterSeenLongestAgoOrDropsTheNewOne) {
  InterpolatorOptions o;
  o.max_characters = 2;
  Interpolator in(chain_types(), o);
  in.push(make_frame(1.0, {{.id = 1}, {.id = 2}}), ns(1.0));
  in.push(make_frame(1.1, {{.id = 1}, {.id = 3}}), ns(1.1));  // 2 was seen longest ago: evicted
  CharacterPose p;
  EXPECT_FALSE(in.sample_at(2, 1.1, p));
  EXPECT_TRUE(in.sample_at(3, 1.1, p));
  EXPECT_EQ(in.stats().evicted, 1u);
  const PushResult r = in.push(make_frame(1.2, {{.id = 1}, {.id = 3}, {.id = 4}}), ns(1.2));  // all in this frame
  EXPECT_EQ(r.accepted, 2);
  EXPECT_EQ(r.rejected, 1);
  EXPECT_EQ(in.stats().dropped, 1u);
  EXPECT_FALSE(in.sample_at(4, 1.2, p));
  EXPECT_EQ(in.stats().characters, 2u);
}

TEST(Interpolator, MalformedFramesLeaveTheRingIntact) {
  Interpolator in(chain_types());
  for (int k = 0; k < 8; ++k)  // the ring is full (8): a bad frame must not cost the oldest one
    in.push(make_frame(1.0 + k * kInterval, {{.angle = k == 0 ? 0.1f : 0.2f}}), ns(1.0 + k * kInterval));
  for (int k = 8; k < 12; ++k) {
    guff::v1::Frame bad = make_frame(1.0 + k * kInterval, {{.angle = 0.3f}});
    bad.mutable_characters(0)->mutable_pose()->resize(27);
    EXPECT_EQ(in.push(bad, ns(1.0 + k * kInterval)).rejected, 1);
  }
  CharacterPose p;
  SampleInfo info;
  ASSERT_TRUE(in.sample_at(1, 1.0, p, &info));
  EXPECT_EQ(info.frames, 8);
  EXPECT_FALSE(info.clamped);
  EXPECT_LT(joint_error(p, 0.1f), 1e-6f);
  guff::v1::Frame other = make_frame(2.0, {{.id = 7}});
  other.mutable_characters(0)->set_type_index(3);  // no such type
  EXPECT_EQ(in.push(other, ns(2.0)).rejected, 1);
  EXPECT_FALSE(in.sample_at(7, 2.0, p));
  // The same frame twice: the second is stale, not a new frame.
  in.push(make_frame(3.0, {{.id = 1}}), ns(3.0));
  in.push(make_frame(3.0, {{.id = 1}}), ns(3.0));
  EXPECT_EQ(in.stats().stale, 1u);
  EXPECT_EQ(in.stats().rejected, 5u);
}

TEST(Interpolator, DelayIsTwoStreamIntervalsOrTheConfiguredSeconds) {
  Interpolator in(chain_types());
  in.push(make_frame(1.0, {{}}, 60.0), ns(1.0));
  EXPECT_NEAR(in.stats().delay, 2.0 / 60.0, 1e-12);
  in.push(make_frame(1.0 + 1.0 / 60, {{}}, 24.0), ns(1.0 + 1.0 / 60));  // the rate changed
  EXPECT_NEAR(in.stats().delay, 2.0 / 24.0, 1e-12);
  Interpolator old(chain_types());  // a server that does not say: the frames' spacing
  old.push(make_frame(1.0, {{}}, 0.0), ns(1.0));
  old.push(make_frame(1.05, {{}}, 0.0), ns(1.05));
  EXPECT_NEAR(old.stats().delay, 0.1, 1e-9);
  InterpolatorOptions o;
  o.delay_seconds = 0.25;
  Interpolator fixed(chain_types(), o);
  EXPECT_TRUE(std::isnan(fixed.server_time_at(ns(1.0))));
  fixed.push(make_frame(1.0, {{}}), ns(1.0));
  EXPECT_NEAR(fixed.server_time_at(ns(2.0)), 1.75, 1e-9);
}

TEST(Interpolator, EveryJointFormatGivesTheSamePose) {
  CharacterPose p;
  std::vector<CharacterPose> got;
  for (PoseFormat f : {guff::v1::POSE_LOCAL_F32, guff::v1::POSE_MODEL_F32, guff::v1::POSE_JOINTS_QUANTIZED}) {
    Interpolator in(chain_types());
    in.push(make_frame(1.0, {{.angle = 0.1f, .format = f}}), ns(1.0));
    in.push(make_frame(1.0 + kInterval, {{.angle = 0.4f, .format = f}}), ns(1.0 + kInterval));
    ASSERT_TRUE(in.sample_at(1, 1.0 + 0.5 * kInterval, p));
    EXPECT_TRUE(p.has_pose);
    // Quantized: each frame within kMaxRotationError; between them at most 1 / cos(phi / 4) of it
    // (phi = 0.9 rad for joint 2 here: 1.026).
    EXPECT_LE(joint_error(p, 0.25f), f == guff::v1::POSE_JOINTS_QUANTIZED ? 1.026f * net::kMaxRotationError : 1e-5f);
  }
  // Without a joint format the transform is still interpolated.
  Interpolator none(chain_types());
  none.push(make_frame(1.0, {{.position = Vec3(0.0f), .format = guff::v1::POSE_NONE}}), ns(1.0));
  none.push(make_frame(1.1, {{.position = Vec3(1.0f), .format = guff::v1::POSE_VERTICES_Q16}}), ns(1.1));
  ASSERT_TRUE(none.sample_at(1, 1.05, p));
  EXPECT_FALSE(p.has_pose);
  EXPECT_TRUE(p.local.empty());
  EXPECT_NEAR(p.position.y, 0.5f, 1e-6f);
}

// Ids coming and going through the open-addressing table (backward-shift deletion): every id of a
// frame is found, with its own pose, and nothing else is.
TEST(Interpolator, ManyIdsComeAndGo) {
  InterpolatorOptions o;
  o.max_characters = 24;
  Interpolator in(chain_types(), o);
  Jitter pick;
  CharacterPose p;
  std::vector<uint32_t> ids;
  for (int k = 0; k < 400; ++k) {
    std::set<uint32_t> present;
    while (present.size() < 12) present.insert(1 + static_cast<uint32_t>(pick(1.0) * 60.0) * 4096u);
    std::vector<Char> chars;
    for (uint32_t id : present) chars.push_back({.id = id, .angle = 0.001f * float(id >> 12)});
    const double t = 1.0 + k * kInterval;
    const PushResult r = in.push(make_frame(t, chars), ns(t));
    ASSERT_EQ(r.accepted, 12) << k;
    for (uint32_t id : present) {
      ASSERT_TRUE(in.sample_at(id, t, p)) << k << " " << id;
      ASSERT_EQ(p.id, id);
      ASSERT_LT(joint_error(p, 0.001f * float(id >> 12)), 1e-6f);
    }
    in.ids(ids);
    ASSERT_LE(ids.size(), 24u);
    EXPECT_EQ(std::set<uint32_t>(ids.begin(), ids.end()).size(), ids.size());
  }
  EXPECT_GT(in.stats().evicted, 100u);
}

// push on one thread (the subscription's), sample on another (the renderer's): the internal mutex
// makes each call see a consistent ring. Checked values: every sample is a pose the frames could give.
TEST(Interpolator, PushAndSampleFromTwoThreads) {
  Interpolator in(chain_types());
  in.push(make_frame(1.0, {{.angle = 0.0f}}), ns(1.0));
  std::vector<guff::v1::Frame> frames;
  for (int k = 1; k <= 600; ++k) frames.push_back(make_frame(1.0 + k * kInterval, {{.angle = 0.001f * float(k)}}));
  std::thread feeder([&] {
    for (int k = 1; k <= 600; ++k) in.push(frames[size_t(k - 1)], ns(1.0 + k * kInterval));
  });
  CharacterPose p;
  SampleInfo info;
  int samples = 0;
  for (int k = 0; k < 20000; ++k) {
    ASSERT_TRUE(in.sample(1, ns(1.0 + 20.0 * k / 20000.0), p, &info));
    // Joint 0 turns by the angle, joint 1 moves by it: the same interpolated angle (<= 0.6 rad).
    const float angle = 2.0f * std::atan2(p.local[0].rotation.z, p.local[0].rotation.w);
    ASSERT_NEAR(angle, p.local[1].translation.y, 1e-4f) << k;
    ++samples;
  }
  feeder.join();
  EXPECT_EQ(samples, 20000);
  EXPECT_EQ(in.stats().frames, 601u);
}

TEST(Interpolator, PushAndSampleAllocateNothingOnceWarm) {
  Interpolator in(chain_types());
  std::vector<CharacterPose> poses(40);
  SampleInfo info;
  const auto chars_at = [](int k) {
    std::vector<Char> c;
    for (uint32_t id = 1; id <= 30; ++id) c.push_back({.id = id, .angle = 0.01f * float(k)});
    // Character 31 leaves for good at frame 5 (in the warm-up, which so meets 32 characters at once);
    // others (100 + k / 200) come and go after: each takes a slot a forgotten one left.
    if (k < 5) c.push_back({.id = 31});
    else c.push_back({.id = 100 + uint32_t(k / 200), .format = guff::v1::POSE_JOINTS_QUANTIZED});
    return c;
  };
  std::vector<guff::v1::Frame> frames;
  for (int k = 0; k < 600; ++k) frames.push_back(make_frame(1.0 + k * kInterval, chars_at(k)));
  const auto step = [&](int k) {
    in.push(frames[size_t(k)], ns(1.05 + k * kInterval));
    for (uint32_t id = 1; id <= 31; ++id) in.sample(id, ns(1.05 + k * kInterval + 0.01), poses[id], &info);
    in.sample(100 + uint32_t(k / 200), ns(1.05 + k * kInterval), poses[32], &info);
  };
  for (int k = 0; k < 10; ++k) step(k);  // warm-up: rings and poses sized
  size_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int k = 10; k < 600; ++k) step(k);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(in.stats().forgotten, 3u);  // 31, then 100 and 101 left and were forgotten
  // Control: a pose that has never held the type grows, and the counter sees it.
  test::AllocationCounter counter;
  CharacterPose fresh;
  ASSERT_TRUE(in.sample(1, ns(20.0), fresh));
  EXPECT_GT(counter.count(), 0u);
}

}  // namespace
}  // namespace guff::client
