// End-to-end: the real guffd on loopback, talked to with real gRPC stubs (deadline on every call).
#include <signal.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <set>

#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/mesh.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/world.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

using Stream = grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>;

uint32_t spawn(guff::v1::Guff::Stub& stub, float x = 0.0f, const std::string& token = "",
               grpc::Status* status = nullptr) {
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  req.mutable_position()->set_x(x);
  guff::v1::SpawnReply reply;
  const grpc::Status s = stub.Spawn(context(5, token).get(), req, &reply);
  if (status) *status = s;
  else EXPECT_TRUE(s.ok()) << s.error_message();
  return reply.id();
}

grpc::Status force_state(guff::v1::Guff::Stub& stub, uint32_t id, const std::string& state,
                         const std::string& token = "") {
  guff::v1::CommandRequest req;
  req.mutable_force_state()->set_id(id);
  req.mutable_force_state()->set_state(state);
  guff::v1::CommandReply reply;
  return stub.Command(context(5, token).get(), req, &reply);
}

const guff::v1::CharacterFrame* find(const guff::v1::Frame& f, uint32_t id) {
  for (const auto& c : f.characters())
    if (c.id() == id) return &c;
  return nullptr;
}

TEST(ServerE2e, InfoCarriesTheServersLoadFigures) {
  Guffd server({"--demo", "--tick-rate", "30"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  // Let a couple of one-second windows pass with a stream open.
  auto ctx = context(60);  // generous: the asan preset on a loaded machine
  std::unique_ptr<Stream> stream = stub->Stream(ctx.get());
  ASSERT_TRUE(stream->Write(report(30, guff::v1::POSE_JOINTS_QUANTIZED)));
  guff::v1::Frame f;
  for (int i = 0; i < 75; ++i) ASSERT_TRUE(stream->Read(&f)) << "frame " << i;
  guff::v1::ServerInfo info;
  ASSERT_TRUE(stub->GetServerInfo(context().get(), {}, &info).ok());
  const auto& st = info.stats();
  EXPECT_GE(st.tick(), 75u);
  EXPECT_GE(st.tick(), f.tick());  // published before the frames of its tick go out
  EXPECT_EQ(st.characters(), 12u);
  EXPECT_EQ(st.streams(), 1u);
  EXPECT_NEAR(st.tick_budget_ms(), 1000.0 / 30.0, 1e-9);
  EXPECT_GT(st.world_ms(), 0.0);
  EXPECT_LT(st.world_ms(), st.tick_budget_ms());
  EXPECT_GT(st.fan_out_ms(), 0.0);
  EXPECT_GE(st.encodes(), 12u * 70u);  // 12 characters per frame, one stream
  ctx->TryCancel();
  (void)stream->Finish();
  EXPECT_EQ(server.stop(), 0);
}

TEST(ServerE2e, InfoTypesSpawnWatchEventsSnapshot) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::ServerInfo info;
  ASSERT_TRUE(stub->GetServerInfo(context().get(), {}, &info).ok());
  EXPECT_EQ(info.tick_rate_hz(), 60u);
  EXPECT_FALSE(info.auth_required());
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &types).ok());
  ASSERT_EQ(types.types_size(), 1);
  const auto& soldier = types.types(0);
  EXPECT_EQ(soldier.name(), "soldier");
  EXPECT_EQ(soldier.bind_local_size(), soldier.parents_size() * 7);
  const uint32_t id = spawn(*stub, 10.0f);
  ASSERT_NE(id, 0u);

  auto ctx = context(10);
  std::unique_ptr<Stream> stream = stub->Stream(ctx.get());
  auto r = report(60);
  r.mutable_interest()->mutable_ids()->add_ids(id);
  ASSERT_TRUE(stream->Write(r));
  guff::v1::Frame f;
  ASSERT_TRUE(stream->Read(&f));
  const auto* c = find(f, id);
  ASSERT_NE(c, nullptr);
  // Spawned idle, which turns to patrol when its clip ends: a first frame that a loaded machine
  // delays past that shows patrol.
  const std::string first = soldier.states(static_cast<int>(c->state_index()));
  EXPECT_TRUE(first == "idle" || first == "patrol") << first;
  EXPECT_FLOAT_EQ(c->position().x(), 10.0f);
  // Forced states and damage change the FSM state the frames carry.
  ASSERT_TRUE(force_state(*stub, id, "attack").ok());
  std::set<std::string> seen;
  for (int i = 0; i < 30 && !seen.count("attack"); ++i) {
    ASSERT_TRUE(stream->Read(&f));
    if ((c = find(f, id))) seen.insert(soldier.states(static_cast<int>(c->state_index())));
  }
  EXPECT_TRUE(seen.count("attack"));
  guff::v1::CommandRequest dmg;
  dmg.mutable_damage()->set_id(id);
  dmg.mutable_damage()->set_hits(100);
  guff::v1::CommandReply cr;
  ASSERT_TRUE(stub->Command(context().get(), dmg, &cr).ok());
  for (int i = 0; i < 120 && !seen.count("death"); ++i) {
    ASSERT_TRUE(stream->Read(&f));
    if ((c = find(f, id))) seen.insert(soldier.states(static_cast<int>(c->state_index())));
  }
  EXPECT_TRUE(seen.count("death"));
  stream->WritesDone();
  while (stream->Read(&f)) {
  }
  EXPECT_TRUE(stream->Finish().ok());

  guff::v1::GetSnapshotRequest sreq;
  sreq.set_include_binary(true);
  guff::v1::Snapshot snap;
  ASSERT_TRUE(stub->GetSnapshot(context().get(), sreq, &snap).ok());
  ASSERT_EQ(snap.characters_size(), 1);
  EXPECT_EQ(snap.characters(0).id(), id);
  EXPECT_EQ(snap.characters(0).state(), "death");
  EXPECT_GT(snap.binary().size(), 100u);
  guff::v1::DespawnRequest dreq;
  dreq.set_id(id);
  guff::v1::DespawnReply drep;
  ASSERT_TRUE(stub->Despawn(context().get(), dreq, &drep).ok());
  EXPECT_EQ(stub->Despawn(context().get(), dreq, &drep).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(server.stop(), 0);
}

// Every wire format decodes to the pose a local World computes for the same spawn and ticks.
TEST(ServerE2e, EachFormatDecodesToTheCorePose) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const uint32_t id = spawn(*stub, 0.0f);
  auto type = config::sample_character_type(sample::make_soldier());
  ASSERT_TRUE(type.ok());
  const auto bind = (*type)->skeleton().bind_local();
  const size_t joints = static_cast<size_t>((*type)->num_joints());
  const size_t vertices = static_cast<size_t>((*type)->mesh()->num_vertices());
  for (auto format : {guff::v1::POSE_LOCAL_F32, guff::v1::POSE_MODEL_F32, guff::v1::POSE_JOINTS_QUANTIZED,
                      guff::v1::POSE_VERTICES_F32, guff::v1::POSE_VERTICES_Q16}) {
    SCOPED_TRACE(guff::v1::PoseFormat_Name(format));
    auto ctx = context(10);
    auto stream = stub->Stream(ctx.get());
    ASSERT_TRUE(stream->Write(report(60, format)));
    guff::v1::Frame f;
    ASSERT_TRUE(stream->Read(&f));
    ctx->TryCancel();
    const auto* c = find(f, id);
    ASSERT_NE(c, nullptr);
    ASSERT_EQ(c->format(), format);
    // The replica: same type, same spawn, as many 1/60 s ticks as the clock says.
    world::World w;
    ASSERT_TRUE(w.add_type(*type).ok());
    auto rid = w.spawn("soldier", {});
    ASSERT_TRUE(rid.ok());
    const long ticks = std::lround(c->clock() / ((*type)->fps_ref() / 60.0));
    for (long t = 0; t < ticks; ++t) w.tick(1.0 / 60.0);
    const world::CharacterView v = w.view(*rid);
    ASSERT_DOUBLE_EQ(v.clock, c->clock());
    std::vector<Transform> pose(joints);
    if (format == guff::v1::POSE_LOCAL_F32 || format == guff::v1::POSE_MODEL_F32) {
      ASSERT_TRUE(net::decode_joints_f32(c->pose(), pose));
      const auto want = format == guff::v1::POSE_LOCAL_F32 ? v.local : v.model;
      for (size_t j = 0; j < joints; ++j) {
        EXPECT_NEAR(glm::length(pose[j].translation - want[j].translation), 0.0f, 1e-5f) << j;
        EXPECT_NEAR(rotation_angle_between(pose[j].rotation, want[j].rotation), 0.0f, 1e-5f) << j;
      }
    } else if (format == guff::v1::POSE_JOINTS_QUANTIZED) {
      ASSERT_TRUE(net::decode_joints_quantized(c->pose(), bind, pose));
      EXPECT_LE(c->pose().size(), joints * 4);
      for (size_t j = 0; j < joints; ++j) {
        EXPECT_LE(rotation_angle_between(pose[j].rotation, v.local[j].rotation), net::kMaxRotationError) << j;
        EXPECT_LE(glm::length(pose[j].translation - v.local[j].translation), 0.01f) << j;
      }
    } else {
      std::vector<Vec3> got(vertices), want(vertices);
      std::vector<JointMatrix> palette(joints);
      SkinJob job;
      job.mesh = (*type)->mesh();
      job.model = v.model;
      job.palette = palette;
      job.positions = want;
      ASSERT_TRUE(job.run());
      Aabb box;
      for (const Vec3& p : want) box.add(p);
      const float tol = format == guff::v1::POSE_VERTICES_F32 ? 1e-4f : glm::length(box.size()) / 65535.0f + 1e-4f;
      ASSERT_TRUE(format == guff::v1::POSE_VERTICES_F32 ? net::decode_vertices_f32(c->pose(), got)
                                                        : net::decode_vertices_q16(c->pose(), got));
      float worst = 0.0f;
      for (size_t i = 0; i < vertices; ++i) worst = std::max(worst, glm::length(got[i] - want[i]));
      EXPECT_LE(worst, tol);
    }
  }
  EXPECT_EQ(server.stop(), 0);
}

// Two clients at 30 and 60 fps on the 60 Hz server: every second tick and every tick (checked
// frame by frame on the server's tick numbers), and the same state change at the same tick.
TEST(ServerE2e, ThirtyAndSixtyFpsClientsSeeTheSameStateChanges) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const uint32_t id = spawn(*stub);
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &types).ok());
  const auto& states = types.types(0).states();
  struct Seen {
    std::vector<FrameMark> marks;
    std::vector<bool> attack;  // per frame: the character is attacking
    std::set<long> clocks;
    std::atomic<int> frames{0};
    std::atomic<bool> failed{false};
  };
  constexpr int kAfterAttack = 30;  // frames each client reads once it has seen the attack
  auto watch = [&](double fps, Seen& seen) {
    auto ctx = context(60);  // a hang guard: the loop ends on frame counts
    auto stream = stub->Stream(ctx.get());
    stream->Write(report(fps));
    guff::v1::Frame f;
    int since_attack = -1;
    while (since_attack < kAfterAttack) {
      if (!stream->Read(&f)) {
        seen.failed = true;
        break;
      }
      const auto* c = find(f, id);
      if (!c) {
        seen.failed = true;
        break;
      }
      const bool attack = states.Get(static_cast<int>(c->state_index())) == "attack";
      seen.marks.push_back({f.tick(), f.drops()});
      seen.attack.push_back(attack);
      seen.clocks.insert(std::lround(c->clock()));
      if (attack && since_attack < 0) since_attack = 0;
      if (since_attack >= 0) ++since_attack;
      ++seen.frames;
    }
    ctx->TryCancel();
    (void)stream->Finish();
  };
  Seen a, b;
  std::thread t30([&] { watch(30, a); });
  std::thread t60([&] { watch(60, b); });
  // Both streams are running (a few frames each) before the state changes.
  const bool both = wait_until([&] { return (a.frames >= 10 || a.failed) && (b.frames >= 10 || b.failed); });
  EXPECT_TRUE(both) << "no frames within 60 s: " << a.frames << " and " << b.frames;
  EXPECT_TRUE(force_state(*stub, id, "attack").ok());
  t30.join();
  t60.join();
  ASSERT_FALSE(a.failed) << "the 30 fps stream ended or lost the character after " << a.frames << " frames";
  ASSERT_FALSE(b.failed) << "the 60 fps stream ended or lost the character after " << b.frames << " frames";
  // Half the frames and all of them: the 30 fps client on every second server tick, the 60 fps
  // one on every tick (any frame a slow reader lost is accounted for by the drops field).
  uint64_t lost_a = 0, lost_b = 0;
  EXPECT_TRUE(on_frame_grid(a.marks, 2, &lost_a));
  EXPECT_TRUE(on_frame_grid(b.marks, 1, &lost_b));
  std::printf("[ 30 fps: %zu frames, ticks %llu..%llu, %llu lost; 60 fps: %zu frames, ticks %llu..%llu, %llu lost ]\n",
              a.marks.size(), static_cast<unsigned long long>(a.marks.front().tick),
              static_cast<unsigned long long>(a.marks.back().tick), static_cast<unsigned long long>(lost_a),
              b.marks.size(), static_cast<unsigned long long>(b.marks.front().tick),
              static_cast<unsigned long long>(b.marks.back().tick), static_cast<unsigned long long>(lost_b));
  // The state change: the last frame before the attack and the first one in it, per client.
  struct Change {
    uint64_t before = 0, first = 0;
  };
  const auto change = [](const Seen& s) {
    Change c;
    for (size_t k = 0; k < s.marks.size(); ++k) {
      if (s.attack[k]) {
        c.first = s.marks[k].tick;
        c.before = k > 0 ? s.marks[k - 1].tick : 0;
        EXPECT_GT(k, 0u) << "attacking before the command";
        break;
      }
    }
    return c;
  };
  const Change ca = change(a), cb = change(b);
  ASSERT_NE(ca.first, 0u);
  ASSERT_NE(cb.first, 0u);
  // One change tick S explains both: each client's last frame before it is earlier than the other's
  // first frame in it.
  EXPECT_LT(std::max(ca.before, cb.before), std::min(ca.first, cb.first))
      << "30 fps: " << ca.before << " -> " << ca.first << ", 60 fps: " << cb.before << " -> " << cb.first;
  // The 60 fps client sees every tick, so (unless it lost that very frame) its first attacking
  // frame is S; the 30 fps client sees it on its next frame: S itself or the tick after.
  if (cb.first == cb.before + 1 && ca.first == ca.before + 2) {
    EXPECT_GE(ca.first, cb.first);
    EXPECT_LE(ca.first - cb.first, 1u);
  }
  // The 30 fps client samples the clock on its own grid: every second reference frame.
  for (long clock : a.clocks) EXPECT_EQ(clock % 2, 0) << clock;
  EXPECT_EQ(server.stop(), 0);
}

TEST(ServerAuth, TokensAndOwnership) {
  const std::string dir = temp_dir("auth");
  { std::ofstream(dir + "/tokens") << "alice-secret\n# a comment\nbob-secret\n"; }
  Guffd server({"--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::ServerInfo info;
  EXPECT_EQ(stub->GetServerInfo(context().get(), {}, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(stub->GetServerInfo(context(5, "wrong").get(), {}, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(stub->GetServerInfo(context(5, "alice-secret").get(), {}, &info).ok());
  EXPECT_TRUE(info.auth_required());
  grpc::Status s;
  spawn(*stub, 0.0f, "", &s);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  const uint32_t id = spawn(*stub, 0.0f, "alice-secret");
  ASSERT_NE(id, 0u);
  EXPECT_EQ(force_state(*stub, id, "attack", "bob-secret").error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(force_state(*stub, id, "attack", "alice-secret").ok());
  {  // A stream without a token ends UNAUTHENTICATED; bob may watch alice's soldier.
    auto ctx = context(5);
    auto stream = stub->Stream(ctx.get());
    stream->Write(report(30));
    guff::v1::Frame f;
    EXPECT_FALSE(stream->Read(&f));
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
    auto bob = context(5, "bob-secret");
    auto watch = stub->Stream(bob.get());
    watch->Write(report(30));
    ASSERT_TRUE(watch->Read(&f));
    EXPECT_NE(find(f, id), nullptr);
    bob->TryCancel();
  }
  EXPECT_EQ(server.stop(), 0);
}

TEST(ServerValidation, BadInputsGetCodesAndTheServerKeepsServing) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  auto spawn_with = [&](auto edit) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    edit(req);
    guff::v1::SpawnReply reply;
    return stub->Spawn(context().get(), req, &reply);
  };
  EXPECT_EQ(spawn_with([](auto& r) { r.mutable_position()->set_x(NAN); }).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(spawn_with([](auto& r) { r.mutable_position()->set_z(INFINITY); }).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(spawn_with([](auto& r) { r.set_heading(NAN); }).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(spawn_with([](auto& r) { r.set_type("dragon"); }).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(spawn_with([](auto& r) { r.set_type(std::string(5000, 'x')); }).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(spawn_with([](auto& r) { r.set_state("flying"); }).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(force_state(*stub, 999, "attack").error_code(), grpc::StatusCode::NOT_FOUND);
  const uint32_t id = spawn(*stub);
  EXPECT_EQ(force_state(*stub, id, "flying").error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(force_state(*stub, id, "").error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  guff::v1::CommandRequest empty;
  guff::v1::CommandReply cr;
  EXPECT_EQ(stub->Command(context().get(), empty, &cr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  guff::v1::CommandRequest fire;
  fire.mutable_fire()->mutable_direction()->set_x(NAN);
  EXPECT_EQ(stub->Command(context().get(), fire, &cr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  guff::v1::CommandRequest move;
  move.mutable_move_entity()->set_entity(77);
  EXPECT_EQ(stub->Command(context().get(), move, &cr).error_code(), grpc::StatusCode::NOT_FOUND);
  guff::v1::CommandRequest dmg;
  dmg.mutable_damage()->set_id(id);
  EXPECT_EQ(stub->Command(context().get(), dmg, &cr).error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  auto stream_status = [&](const guff::v1::ClientReport& r) {
    auto ctx = context(5);
    auto stream = stub->Stream(ctx.get());
    stream->Write(r);
    guff::v1::Frame f;
    while (stream->Read(&f)) {
    }
    return stream->Finish();
  };
  for (double fps : {-1.0, 0.0, double{NAN}, double{INFINITY}, 1e9}) {
    const grpc::Status s = stream_status(report(fps));
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << fps;
    EXPECT_FALSE(s.error_message().empty());
  }
  auto big = report(30);
  for (uint32_t i = 0; i < 5000; ++i) big.mutable_interest()->mutable_ids()->add_ids(i);
  EXPECT_EQ(stream_status(big).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  auto sphere = report(30);
  sphere.mutable_interest()->mutable_radius()->set_radius(-1.0f);
  EXPECT_EQ(stream_status(sphere).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto fmt = report(30);
  fmt.set_format(static_cast<guff::v1::PoseFormat>(99));
  EXPECT_EQ(stream_status(fmt).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (uint32_t kbps : {1u, 15u, 1000001u}) {  // a budget is 0 (none) or in [16, 1,000,000] kbit/s
    auto budget = report(30);
    budget.set_max_kbps(kbps);
    const grpc::Status s = stream_status(budget);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << kbps;
    EXPECT_NE(s.error_message().find("max_kbps"), std::string::npos) << s.error_message();
  }
  for (float half : {-0.1f, 3.2f, float{NAN}}) {
    auto view = report(30);
    view.mutable_view()->mutable_forward()->set_x(1.0f);
    view.mutable_view()->set_half_angle(half);
    EXPECT_EQ(stream_status(view).error_code(), grpc::StatusCode::INVALID_ARGUMENT) << half;
  }
  auto eye = report(30);
  eye.mutable_view()->mutable_eye()->set_y(INFINITY);
  EXPECT_EQ(stream_status(eye).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  guff::v1::ServerInfo info;
  EXPECT_TRUE(stub->GetServerInfo(context().get(), {}, &info).ok());
  EXPECT_EQ(server.stop(), 0);
}

// A client that never reads: the server keeps one pending frame for it (memory bounded) and a
// healthy client keeps its full rate.
TEST(ServerFaults, StalledReaderKeepsMemoryBoundedAndOthersAtRate) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const auto server_tick = [&] {
    guff::v1::ServerInfo info;
    return stub->GetServerInfo(context().get(), {}, &info).ok() ? info.stats().tick() : 0;
  };
  auto stalled_ctx = context(120);
  auto stalled = stub->Stream(stalled_ctx.get());
  ASSERT_TRUE(stalled->Write(report(60, guff::v1::POSE_VERTICES_F32)));
  // The stalled stream is registered and has been offered 30 frames (its first ~40 MB) before
  // the baseline is taken.
  uint64_t from = 0;
  ASSERT_TRUE(wait_until([&] {
    guff::v1::ServerInfo info;
    if (!stub->GetServerInfo(context().get(), {}, &info).ok() || info.stats().streams() != 1) return false;
    if (from == 0) from = info.stats().tick();
    return info.stats().tick() >= from + 30;
  })) << "the stalled stream never registered";
  const long rss_before = server.rss_kib();
  auto ctx = context(120);
  auto healthy = stub->Stream(ctx.get());
  ASSERT_TRUE(healthy->Write(report(30, guff::v1::POSE_JOINTS_QUANTIZED)));
  // 60 frames after the first: 120 server ticks, each offering the stalled stream a ~1.3 MB frame.
  constexpr int kFrames = 61;
  std::vector<FrameMark> marks;
  guff::v1::Frame f;
  while (static_cast<int>(marks.size()) < kFrames && healthy->Read(&f)) {
    marks.push_back({f.tick(), f.drops()});
    EXPECT_EQ(f.characters_size(), 12);
  }
  ASSERT_EQ(static_cast<int>(marks.size()), kFrames) << "the healthy stream ended";
  const long rss_after = server.rss_kib();
  // The healthy client keeps its full rate: a frame on every second tick, none lost.
  uint64_t lost = 0;
  EXPECT_TRUE(on_frame_grid(marks, 2, &lost));
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(f.drops(), 0u);
  EXPECT_EQ(marks.back().tick - marks[1].tick, uint64_t{2 * (kFrames - 2)});
  EXPECT_GE(server_tick(), from + 150);
  // ~1.3 MB a frame for the stalled stream at 60 Hz would be ~160 MB over 120 ticks if queued.
  EXPECT_LT(rss_after - rss_before, 48 * 1024) << rss_before << " -> " << rss_after << " KiB";
  std::printf("[ stalled reader: server RSS %ld -> %ld KiB; healthy client %d frames over ticks %llu..%llu ]\n",
              rss_before, rss_after, kFrames, static_cast<unsigned long long>(marks.front().tick),
              static_cast<unsigned long long>(marks.back().tick));
  stalled_ctx->TryCancel();
  ctx->TryCancel();
  EXPECT_EQ(server.stop(), 0);
}

// 500 streams opened and dropped (half mid-stream without reading), then the server still serves.
TEST(ServerFaults, FiveHundredConnectDisconnectCycles) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const long rss_start = server.rss_kib();
  for (int i = 0; i < 500; ++i) {
    auto ctx = context(5);
    auto stream = stub->Stream(ctx.get());
    stream->Write(report(60, i % 2 ? guff::v1::POSE_JOINTS_QUANTIZED : guff::v1::POSE_NONE));
    if (i % 2 == 0) {
      guff::v1::Frame f;
      ASSERT_TRUE(stream->Read(&f)) << i;
    }
    ctx->TryCancel();  // the client vanishes
  }
  // A fresh channel per cycle too (new TCP connections).
  for (int i = 0; i < 20; ++i) {
    auto s = server.stub();
    guff::v1::ServerInfo info;
    ASSERT_TRUE(s->GetServerInfo(context().get(), {}, &info).ok());
  }
  auto ctx = context(5);
  auto stream = stub->Stream(ctx.get());
  stream->Write(report(30));
  guff::v1::Frame f;
  ASSERT_TRUE(stream->Read(&f));
  EXPECT_EQ(f.characters_size(), 12);
  ctx->TryCancel();
  std::printf("[ 500 cycles: server RSS %ld -> %ld KiB ]\n", rss_start, server.rss_kib());
  EXPECT_LT(server.rss_kib() - rss_start, 64 * 1024);
  EXPECT_EQ(server.stop(), 0);
}

TEST(ServerShutdown, SigtermWhileStreamingEndsStreamsWithAStatus) {
  const std::string dir = temp_dir("sigterm");
  Guffd server({"--demo", "--snapshot-out", dir + "/world.snapshot"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  auto ctx = context(10);
  auto stream = stub->Stream(ctx.get());
  ASSERT_TRUE(stream->Write(report(60, guff::v1::POSE_LOCAL_F32)));
  guff::v1::Frame f;
  ASSERT_TRUE(stream->Read(&f));
  kill(server.pid(), SIGTERM);
  while (stream->Read(&f)) {
  }
  const grpc::Status s = stream->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE) << s.error_message();
  EXPECT_EQ(server.stop(SIGTERM, 10.0), 0);
  std::ifstream snap(dir + "/world.snapshot", std::ios::binary);
  EXPECT_TRUE(snap.good()) << "snapshot written at shutdown";
}

}  // namespace
}  // namespace guff::test
