// The SDK's interpolation against the authoritative clock (guff/client/interpolator.h, "Error
// bound"; docs/sdk.md): a 30 fps stream rendered at 60, 90 and 144 Hz gives poses within the
// stream's bound of the authoritative pose at the sampled server time.
//
// The stream is guffd's own (server/ Publisher and TypeCatalogue over a World of sample soldiers,
// test::LocalServer), in POSE_LOCAL_F32 and POSE_JOINTS_QUANTIZED, with no wall clock: the local
// steady clock is server time + 1000 s, each frame arrives 40 ms plus a deterministic pseudo-random
// jitter in [0, 5 ms) after it was sampled, and the renders fall on exact instants. The World ticks
// at 720 Hz so that it is its own reference: the authoritative pose at a server time is the World's
// pose after the tick at that time (every render instant's ideal server time, t0 + n / rate with
// rate 60, 90 or 144, is a tick: 720 / rate ticks apart), while the 30 fps stream samples every
// 24th tick exactly as guffd at any tick rate does.
//
// For a render at local time T the ideal server time is s* = T - 1000 s - 40 ms - delay (the
// latency and delay a perfect clock would show); the Interpolator samples s from its estimate. The
// error against the authoritative pose P(s*) splits, by the triangle inequality, into
//   (a) Q(s*) vs F(s*): the format's quantization carried through the interpolation (0 for f32),
//       asserted within kMaxRotationError / cos(phi / 4) per joint and the translation bound;
//   (b) F(s*) vs P(s*): the exact poses' interpolation against the curve itself, which no client
//       can remove (F(s*) is asserted to be the textbook slerp / lerp of the two frames);
//   (c) Q(s) vs Q(s*): the clock estimate's error, |s - s*| asserted within the jitter;
// where F and Q are the f32 and quantized streams' interpolations. Each part and the totals are
// printed per render rate and format (max and 99th percentile over the rendered poses; a pose's
// error is its worst joint) and recorded as test properties.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "client/stream_fixture.h"
#include "guff/client/interpolator.h"
#include "guff/client/pose.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/model.h"
#include "guff/wire/pose_codec.h"
#include "support/test_support.h"

namespace guff::client {
namespace {

constexpr double kFps = 30.0;
constexpr int64_t kLocalOffsetNs = 1'000'000'000'000;  // local steady clock = server time + 1000 s
constexpr int64_t kLatencyNs = 40'000'000;
constexpr double kJitter = 0.005;  // seconds: [0, 5 ms)
constexpr double kT0 = 1.0;        // server time of the first render (the stream has run 1 s)
const double kDelay = 2.0 / kFps;  // the Interpolator's default: two stream intervals

struct Jitter {  // deterministic, in [0, j)
  uint64_t state = 0x243f6a8885a308d3ull;
  double operator()(double j) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return j * static_cast<double>(state >> 11) * 0x1p-53;
  }
};

struct Percentiles {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double max() const { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
  double p99() {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(v.size())))];
  }
};

// The worst joint of one pose against another.
struct PoseError {
  double rotation = 0.0;     // rad, parent-relative, worst joint
  double translation = 0.0;  // units, parent-relative, worst component
  double model = 0.0;        // units, model-space joint positions, worst joint
  double world = 0.0;        // units, world-space joint positions (what is drawn), worst joint
  double position = 0.0;     // units, world position of the model origin
  double heading = 0.0;      // rad
};

struct PoseRef {
  std::span<const Transform> local;
  Vec3 position{0.0f};
  float heading = 0.0f;
};
PoseRef ref_of(const CharacterPose& p) { return {p.local, p.position, p.heading}; }

PoseError compare(const TypeInfo& type, const PoseRef& a, const PoseRef& b) {
  PoseError e;
  static thread_local std::vector<Transform> ma, mb;
  ma.resize(type.num_joints());
  mb.resize(type.num_joints());
  EXPECT_TRUE(local_to_model(type.parents, a.local, ma));
  EXPECT_TRUE(local_to_model(type.parents, b.local, mb));
  for (size_t j = 0; j < type.num_joints(); ++j) {
    e.rotation = std::max(e.rotation, double(rotation_angle_between(a.local[j].rotation, b.local[j].rotation)));
    for (int k = 0; k < 3; ++k)
      e.translation =
          std::max(e.translation, std::fabs(double(a.local[j].translation[k]) - double(b.local[j].translation[k])));
    e.model = std::max(e.model, double(glm::length(ma[j].translation - mb[j].translation)));
    const Vec3 wa = transform_point(Transform{a.position, net::rotation_of_heading(a.heading)}, ma[j].translation);
    const Vec3 wb = transform_point(Transform{b.position, net::rotation_of_heading(b.heading)}, mb[j].translation);
    e.world = std::max(e.world, double(glm::length(wa - wb)));
  }
  e.position = glm::length(a.position - b.position);
  e.heading = std::fabs(std::remainder(double(a.heading) - double(b.heading), 2.0 * M_PI));
  return e;
}

// What one render rate and format measured.
struct Report {
  Percentiles rotation, translation, model, world, position, heading;  // total, vs the authoritative pose
  Percentiles a_rotation, a_ratio, a_world, b_rotation, b_world, c_rotation, c_world;  // parts
  Percentiles c_time;                                                                  // |s - s*|, seconds
  int poses = 0, discontinuities = 0, extrapolated = 0, clamped = 0;
  void add_total(const PoseError& e) {
    rotation.add(e.rotation);
    translation.add(e.translation);
    model.add(e.model);
    world.add(e.world);
    position.add(e.position);
    heading.add(e.heading);
  }
};

// One rendered pose of one character, both formats. `star` is the authoritative pose at s*, `fa`
// and `fb` the authoritative poses of the two frames around s* (the stream's exact content),
// `range` the larger translation range R of the two quantized frames.
struct Sampled {
  CharacterPose f_s, f_star, q_s, q_star;
  SampleInfo info_s, info_star;
};

void evaluate(const TypeInfo& type, const Sampled& x, double s_star, const PoseRef& star, const PoseRef& fa,
              const PoseRef& fb, float range, Report& f, Report& q, const std::string& where) {
  // (c) the clock: the estimate follows the fastest frame, so s lies in [s* - jitter, s*].
  const double dt = x.info_s.server_time - s_star;
  EXPECT_LE(dt, 2e-9) << where;
  EXPECT_GE(dt, -kJitter - 2e-9) << where;
  // No render waited for a frame: two intervals of delay absorb 5 ms of jitter.
  EXPECT_FALSE(x.info_s.extrapolated || x.info_s.clamped) << where;
  for (Report* r : {&f, &q}) {
    ++r->poses;
    r->c_time.add(std::fabs(dt));
    if (x.info_s.state_changed || x.info_s.sequence_changed) ++r->discontinuities;
    if (x.info_s.extrapolated) ++r->extrapolated;
    if (x.info_s.clamped) ++r->clamped;
  }
  // (b) F(s*) is the slerp / lerp of the stream's two frames (checked against the double-precision
  // textbook slerp), and its distance to the authoritative pose is the curve's own.
  const double u = (s_star - x.info_star.from_time) / (x.info_star.to_time - x.info_star.from_time);
  EXPECT_NEAR(double(x.info_star.t), u, 1e-6) << where;
  for (size_t j = 0; j < type.num_joints(); ++j) {
    const Quat want = slerp_reference(fa.local[j].rotation, fb.local[j].rotation, u);
    EXPECT_LT(rotation_angle_between(x.f_star.local[j].rotation, want), 5e-6f) << where << " joint " << j;
    const Vec3 t = fa.local[j].translation + float(u) * (fb.local[j].translation - fa.local[j].translation);
    EXPECT_LT(glm::length(x.f_star.local[j].translation - t), 1e-4f) << where << " joint " << j;
  }
  const PoseError b = compare(type, ref_of(x.f_star), star);
  // (a) quantization through the interpolation: per joint within kMaxRotationError / cos(phi / 4)
  // (first order: the slerp of two points each within e of the exact ones stays within
  // e (sin((1-u)th) + sin(u th)) / sin(th) <= e / cos(th / 2) of the exact slerp, th = phi / 2 the
  // arc on the unit sphere), translations within the larger frame bound.
  double a_rot = 0.0, a_ratio = 0.0;
  const double t_bound = std::max(double(range) * double(net::kTranslationErrorOfRange), double(net::kStaticTolerance));
  for (size_t j = 0; j < type.num_joints(); ++j) {
    const double phi = rotation_angle_between(fa.local[j].rotation, fb.local[j].rotation);
    const double bound = double(net::kMaxRotationError) / std::cos(phi / 4.0) + 1e-6;
    const double e = rotation_angle_between(x.q_star.local[j].rotation, x.f_star.local[j].rotation);
    a_rot = std::max(a_rot, e);
    a_ratio = std::max(a_ratio, e / double(net::kMaxRotationError));
    EXPECT_LE(e, bound) << where << " joint " << j << " phi " << phi;
    for (int k = 0; k < 3; ++k)
      EXPECT_LE(std::fabs(double(x.q_star.local[j].translation[k]) - double(x.f_star.local[j].translation[k])),
                t_bound + 1e-6)
          << where << " joint " << j;
  }
  q.a_rotation.add(a_rot);
  q.a_ratio.add(a_ratio);
  q.a_world.add(compare(type, ref_of(x.q_star), ref_of(x.f_star)).world);
  f.a_rotation.add(0.0);
  f.a_world.add(0.0);
  // Totals, and (c)'s effect on the pose.
  const PoseError tf = compare(type, ref_of(x.f_s), star), tq = compare(type, ref_of(x.q_s), star);
  const PoseError cf = compare(type, ref_of(x.f_s), ref_of(x.f_star));
  const PoseError cq = compare(type, ref_of(x.q_s), ref_of(x.q_star));
  f.add_total(tf);
  q.add_total(tq);
  for (Report* r : {&f, &q}) {
    r->b_rotation.add(b.rotation);
    r->b_world.add(b.world);
  }
  f.c_rotation.add(cf.rotation);
  q.c_rotation.add(cq.rotation);
  f.c_world.add(cf.world);
  q.c_world.add(cq.world);
  // The decomposition (per pose, worst joints: each part's worst bounds its joint's share).
  EXPECT_LE(tf.rotation, b.rotation + cf.rotation + 1e-5) << where;
  EXPECT_LE(tq.rotation, a_rot + b.rotation + cq.rotation + 1e-5) << where;
}

void print(const char* what, double rate, const char* format, Report& r) {
  std::printf(
      "[ %s, %.0f fps at %3.0f Hz, %-21s %5d poses: rotation max %.5f p99 %.5f rad; world joints max %.4f p99 %.4f "
      "(local translation max %.4f p99 %.4f, model joints max %.4f, position max %.4f, heading max %.2g) | (a) "
      "quantization max %.5f rad = %.3f x kMaxRotationError, world joints max %.4f | (b) curve max %.5f p99 %.5f rad, "
      "world joints max "
      "%.4f p99 %.4f | (c) clock max %.2f p99 %.2f ms: rotation max %.5f, world joints max %.4f | %d across a "
      "state/sequence change, %d extrapolated, %d held ]\n",
      what, kFps, rate, format, r.poses, r.rotation.max(), r.rotation.p99(), r.world.max(), r.world.p99(),
      r.translation.max(), r.translation.p99(), r.model.max(), r.position.max(), r.heading.max(), r.a_rotation.max(),
      r.a_ratio.max(), r.a_world.max(), r.b_rotation.max(), r.b_rotation.p99(), r.b_world.max(), r.b_world.p99(),
      1e3 * r.c_time.max(), 1e3 * r.c_time.p99(), r.c_rotation.max(), r.c_world.max(), r.discontinuities,
      r.extrapolated, r.clamped);
  const std::string key = std::string(what) + "_" + std::to_string(int(rate)) + "hz_" + format;
  ::testing::Test::RecordProperty(key + "_rotation_max_rad", std::to_string(r.rotation.max()));
  ::testing::Test::RecordProperty(key + "_rotation_p99_rad", std::to_string(r.rotation.p99()));
  ::testing::Test::RecordProperty(key + "_translation_max", std::to_string(r.translation.max()));
  ::testing::Test::RecordProperty(key + "_world_joints_max", std::to_string(r.world.max()));
  ::testing::Test::RecordProperty(key + "_world_joints_p99", std::to_string(r.world.p99()));
}

float range_of(const guff::v1::CharacterFrame& c) {
  float r = 0.0f;
  if (c.pose().size() >= 6) std::memcpy(&r, c.pose().data() + 2, 4);
  return r;
}

int64_t receive_ns(double server_time, double jitter) {
  return kLocalOffsetNs + kLatencyNs + std::llround((server_time + jitter) * 1e9);
}

// The authoritative state after one tick: every character's local pose, position and heading.
struct Tick {
  std::vector<std::vector<Transform>> local;
  std::vector<Vec3> position;
  std::vector<float> heading;
};

TEST(ClientInterpolation, ThirtyFpsRenderedAt60And90And144HzStaysWithinTheStreamsBound) {
  constexpr double kTickRate = 720.0;
  constexpr int kTicks = 720 * 12;
  test::LocalServer server(kTickRate);
  // Standing (idle, then patrolling), walking, running (flee, then patrol), and one that detects an
  // enemy and alternates alert / attack: transitions, root motion, fast joints.
  const std::vector<world::CharacterId> ids = {server.spawn(Vec3(0.0f), 0.0f, "idle"),
                                               server.spawn(Vec3(3000.0f, 0.0f, 0.0f), 0.7f, "patrol"),
                                               server.spawn(Vec3(-3000.0f, 3000.0f, 0.0f), -2.0f, "flee"),
                                               server.spawn(Vec3(0.0f, -3000.0f, 0.0f), 1.0f, "idle")};
  server.world().add_entity(world::EntityKind::kEnemy, Vec3(150.0f, -3000.0f, 0.0f));
  const size_t sf = server.add_stream(kFps, guff::v1::POSE_LOCAL_F32);
  const size_t sq = server.add_stream(kFps, guff::v1::POSE_JOINTS_QUANTIZED);
  auto built = TypeTable::build(server.list_types());
  ASSERT_TRUE(built.ok());
  const auto types = std::make_shared<const TypeTable>(*built);
  const TypeInfo& type = *types->at(0);
  Interpolator in_f(types), in_q(types);

  std::vector<Tick> ring(512);
  const auto tick_of = [&](double server_time) { return std::llround(server_time * kTickRate); };
  const auto at = [&](int64_t tick) -> Tick& { return ring[size_t(tick) % ring.size()]; };
  std::map<std::pair<uint32_t, int64_t>, float> ranges;  // (id, tick) -> the quantized frame's R
  std::deque<std::pair<int64_t, guff::v1::Frame>> pending_f, pending_q;
  Jitter jitter;

  struct Cursor {
    explicit Cursor(double r) : rate(r) {}
    double rate;
    int64_t n = 0;
    Report f, q;
    double s_star() const { return kT0 + double(n) / rate; }
    int64_t render_ns() const {
      return kLocalOffsetNs + kLatencyNs + std::llround(kDelay * 1e9) + std::llround(s_star() * 1e9);
    }
  };
  std::vector<Cursor> cursors = {Cursor(60.0), Cursor(90.0), Cursor(144.0)};
  const double t_end = double(kTicks) / kTickRate - 0.2;
  Sampled x;
  int quantized_sign_flips = 0;
  std::vector<Transform> prev_q(type.num_joints()), cur_q(type.num_joints());
  bool have_prev_q = false;

  for (int64_t n = 1; n <= kTicks; ++n) {
    server.tick();
    const double now = server.world().time();
    Tick& t = at(n);
    t.local.resize(ids.size());
    t.position.resize(ids.size());
    t.heading.resize(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      const world::CharacterView v = server.world().view(ids[i]);
      t.local[i].assign(v.local.begin(), v.local.end());
      t.position[i] = v.world.translation;
      t.heading[i] = net::heading_of(v.world.rotation);
    }
    ASSERT_EQ(server.got(sf), server.got(sq));
    if (server.got(sf)) {  // both streams' frames travel the same path: the same delay
      const int64_t r = receive_ns(server.frame(sf).server_time(), jitter(kJitter));
      pending_f.emplace_back(r, server.frame(sf));
      pending_q.emplace_back(r, server.frame(sq));
      for (const auto& c : server.frame(sq).characters()) ranges[{c.id(), n}] = range_of(c);
      // The case the shortest arc is for: consecutive quantized frames with opposite signs.
      ASSERT_EQ(decode_local(type, server.frame(sq).characters(0), cur_q), DecodeStatus::kOk);
      if (have_prev_q)
        for (size_t j = 0; j < cur_q.size(); ++j)
          quantized_sign_flips += glm::dot(prev_q[j].rotation, cur_q[j].rotation) < 0.0f;
      std::swap(prev_q, cur_q);
      have_prev_q = true;
    }
    // Renders in time order across the rates, each once every frame that can have arrived by then
    // (sampled at server time <= T - 1000 s - 40 ms) is published.
    for (;;) {
      Cursor* c = nullptr;
      for (Cursor& k : cursors)
        if (k.s_star() <= t_end && (c == nullptr || k.render_ns() < c->render_ns())) c = &k;
      if (c == nullptr || double(c->render_ns() - kLocalOffsetNs - kLatencyNs) * 1e-9 > now + 1e-9) break;
      const int64_t render = c->render_ns();
      for (auto* pending : {&pending_f, &pending_q})
        while (!pending->empty() && pending->front().first <= render) {
          (pending == &pending_f ? in_f : in_q).push(pending->front().second, pending->front().first);
          pending->pop_front();
        }
      const double s_star = c->s_star();
      if (s_star >= kT0) {
        for (size_t i = 0; i < ids.size(); ++i) {
          const std::string where = "rate " + std::to_string(int(c->rate)) + " render " + std::to_string(c->n) +
                                    " character " + std::to_string(i);
          ASSERT_TRUE(in_f.sample(ids[i], render, x.f_s, &x.info_s)) << where;
          ASSERT_TRUE(in_q.sample(ids[i], render, x.q_s)) << where;
          ASSERT_TRUE(in_f.sample_at(ids[i], s_star, x.f_star, &x.info_star)) << where;
          ASSERT_TRUE(in_q.sample_at(ids[i], s_star, x.q_star)) << where;
          const int64_t ts = tick_of(s_star), ta = tick_of(x.info_star.from_time), tb = tick_of(x.info_star.to_time);
          ASSERT_GT(ta + int64_t(ring.size()), n) << "the reference ring is too short";
          const PoseRef star{at(ts).local[i], at(ts).position[i], at(ts).heading[i]};
          const PoseRef fa{at(ta).local[i], at(ta).position[i], at(ta).heading[i]};
          const PoseRef fb{at(tb).local[i], at(tb).position[i], at(tb).heading[i]};
          const float range = std::max(ranges[{ids[i], ta}], ranges[{ids[i], tb}]);
          evaluate(type, x, s_star, star, fa, fb, range, c->f, c->q, where);
          if (::testing::Test::HasFailure()) return;
        }
      }
      ++c->n;
    }
  }
  EXPECT_GT(quantized_sign_flips, 0) << "the stream should exercise the quantized format's sign flips";
  for (Cursor& c : cursors) {
    EXPECT_GT(c.f.poses, int(4 * 10 * c.rate));
    EXPECT_GT(c.f.discontinuities, 0);
    print("soldier", c.rate, "POSE_LOCAL_F32", c.f);
    print("soldier", c.rate, "POSE_JOINTS_QUANTIZED", c.q);
  }
  std::printf("[ soldier stream: %d joint-frame pairs with opposite quantized signs (character 0) ]\n",
              quantized_sign_flips);
}

// Bob's clip (../shared/data/md5), sampled straight from the clip: the authoritative pose at any
// server time is SampleJob at keyframe position time x frameRate, so the reference needs no tick
// grid. BoarMan's bind pose (no clip): a still pose, where interpolation adds exactly nothing.
TEST(ClientInterpolation, BobAndBoarManClips) {
  GUFF_REQUIRE_MD5_DATA();
  for (const char* name : {"Bob", "BoarMan"}) {
    SCOPED_TRACE(name);
    auto model = load_model(test::md5_data_dir() + "/" + name + ".md5mesh");
    ASSERT_TRUE(model.ok()) << model.error().to_string();
    const Skeleton& sk = *model->skeleton;
    std::shared_ptr<const Clip> clip;
    if (std::string(name) == "Bob") {
      auto c = load_clip(test::md5_data_dir() + "/Bob.md5anim", sk);
      ASSERT_TRUE(c.ok()) << c.error().to_string();
      clip = *c;
    }
    guff::v1::ListTypesReply reply;
    auto* info = reply.add_types();
    info->set_name(name);
    info->set_fps_ref(60.0);
    for (int j = 0; j < sk.num_joints(); ++j) {
      info->add_joint_names(sk.names()[size_t(j)]);
      info->add_parents(sk.parents()[size_t(j)]);
      const Transform& b = sk.bind_local()[size_t(j)];
      for (float f :
           {b.translation.x, b.translation.y, b.translation.z, b.rotation.x, b.rotation.y, b.rotation.z, b.rotation.w})
        info->add_bind_local(f);
    }
    auto built = TypeTable::build(reply);
    ASSERT_TRUE(built.ok()) << built.error().to_string();
    const auto types = std::make_shared<const TypeTable>(*built);
    const TypeInfo& type = *types->at(0);
    const double duration = clip ? double(clip->duration()) : 4.0;
    const auto pose_at = [&](double time, std::vector<Transform>& out) {
      out.resize(size_t(sk.num_joints()));
      if (!clip) {
        out.assign(sk.bind_local().begin(), sk.bind_local().end());
        return;
      }
      SampleJob job;
      job.clip = clip.get();
      job.position = static_cast<float>(time * clip->frame_rate());
      job.output = out;
      ASSERT_TRUE(job.run());
    };
    // The frames, encoded as the server encodes them.
    std::vector<std::pair<int64_t, guff::v1::Frame>> frames_f, frames_q;
    Jitter jitter;
    std::vector<Transform> local;
    for (int k = 0; k / kFps <= duration; ++k) {
      const double s = k / kFps;
      pose_at(s, local);
      const int64_t r = receive_ns(s, jitter(kJitter));
      for (auto* frames : {&frames_f, &frames_q}) {
        guff::v1::Frame f;
        f.set_server_time(s);
        f.set_fps(kFps);
        auto* c = f.add_characters();
        c->set_id(1);
        c->set_format(frames == &frames_f ? guff::v1::POSE_LOCAL_F32 : guff::v1::POSE_JOINTS_QUANTIZED);
        if (frames == &frames_f) net::encode_joints_f32(local, *c->mutable_pose());
        else net::encode_joints_quantized(local, sk.bind_local(), *c->mutable_pose());
        c->mutable_position();
        frames->emplace_back(r, std::move(f));
      }
    }
    for (double rate : {60.0, 90.0, 144.0}) {
      Interpolator in_f(types), in_q(types);
      Report f, q;
      size_t next = 0;
      Sampled x;
      std::vector<Transform> star, fa, fb;
      for (int64_t n = 0;; ++n) {
        const double s_star = 0.5 + double(n) / rate;
        if (s_star > duration - 0.1) break;
        const int64_t render = kLocalOffsetNs + kLatencyNs + std::llround(kDelay * 1e9) + std::llround(s_star * 1e9);
        for (; next < frames_f.size() && frames_f[next].first <= render; ++next) {
          in_f.push(frames_f[next].second, frames_f[next].first);
          in_q.push(frames_q[next].second, frames_q[next].first);
        }
        ASSERT_TRUE(in_f.sample(1, render, x.f_s, &x.info_s));
        ASSERT_TRUE(in_q.sample(1, render, x.q_s));
        ASSERT_TRUE(in_f.sample_at(1, s_star, x.f_star, &x.info_star));
        ASSERT_TRUE(in_q.sample_at(1, s_star, x.q_star));
        pose_at(s_star, star);
        pose_at(x.info_star.from_time, fa);
        pose_at(x.info_star.to_time, fb);
        const size_t ka = size_t(std::llround(x.info_star.from_time * kFps)), kb = ka + 1;
        const float range = std::max(range_of(frames_q[ka].second.characters(0)),
                                     kb < frames_q.size() ? range_of(frames_q[kb].second.characters(0)) : 0.0f);
        evaluate(type, x, s_star, {star}, {fa}, {fb}, range, f, q, std::string(name) + " render " + std::to_string(n));
        if (::testing::Test::HasFailure()) return;
      }
      if (!clip) {
        EXPECT_LT(f.rotation.max(), 1e-6);  // a still pose: nothing but the format's error (and rounding)
      }
      print(name, rate, "POSE_LOCAL_F32", f);
      print(name, rate, "POSE_JOINTS_QUANTIZED", q);
    }
  }
}

}  // namespace
}  // namespace guff::client
