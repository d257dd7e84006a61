// End-to-end: one client cannot starve the rest (issue 11). The real guffd on loopback, a world of
// 300 sample soldiers at 30 Hz, and at once:
//   * an abusive client asking for every character's skinned vertices at 120 fps: over the
//     skinned-vertex limit, refused RESOURCE_EXHAUSTED with what to change;
//   * a greedy client asking for 250 characters' float32 vertices at 120 fps (~14 MB a frame,
//     over the fan-out budget of a tick): served its fair share, the rest skipped and counted;
//   * two loops of GetSnapshot with the binary;
//   * a healthy client of 50 characters in quantized joints at 30 fps: a frame on every tick.
// Asserted by frame counts over server ticks (Frame.tick), never by wall time.
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "net/net_support.h"
#include "server_limits.h"

namespace guff::test {
namespace {

using Stream = grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>;

guff::v1::ClientReport watch_ids(double fps, guff::v1::PoseFormat format, const std::vector<uint32_t>& ids) {
  guff::v1::ClientReport r = report(fps, format);
  for (uint32_t id : ids) r.mutable_interest()->mutable_ids()->add_ids(id);
  return r;
}

TEST(ServerFairness, AnAbusiveClientAndSnapshotLoopsDoNotSlowAHealthyOne) {
  Guffd server({"--demo", "--demo-soldiers", "300", "--tick-rate", "30", "--threads", "2"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  std::vector<uint32_t> ids;
  ASSERT_TRUE(wait_until([&] {
    guff::v1::GetSnapshotRequest req;
    guff::v1::Snapshot snap;
    if (!stub->GetSnapshot(context().get(), req, &snap).ok()) return false;
    ids.clear();
    for (const auto& c : snap.characters()) ids.push_back(c.id());
    return ids.size() == 300;
  })) << "the demo world did not reach 300 soldiers";
  std::sort(ids.begin(), ids.end());

  // The abusive client: refused up front, saying what to change.
  {
    auto ctx = context(60);
    auto abusive = stub->Stream(ctx.get());
    ASSERT_TRUE(abusive->Write(report(120, guff::v1::POSE_VERTICES_Q16)));
    guff::v1::Frame f;
    int frames = 0;
    while (abusive->Read(&f)) ++frames;
    const grpc::Status s = abusive->Finish();
    EXPECT_EQ(frames, 0);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    EXPECT_NE(s.error_message().find("300 characters in POSE_VERTICES_Q16"), std::string::npos) << s.error_message();
    EXPECT_NE(s.error_message().find(std::to_string(server::limits::kMaxVertexCharacters)), std::string::npos);
    EXPECT_NE(s.error_message().find("narrow the interest"), std::string::npos) << s.error_message();
  }

  // The greedy client and the snapshot loops run while the healthy client counts its frames.
  std::atomic<bool> done{false};
  // The greedy client takes frames of any size (gRPC's default is 4 MiB).
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  auto greedy_stub =
      guff::v1::Guff::NewStub(grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  auto greedy_ctx = context(300);
  auto greedy = greedy_stub->Stream(greedy_ctx.get());
  ASSERT_TRUE(greedy->Write(
      watch_ids(120, guff::v1::POSE_VERTICES_F32, std::vector<uint32_t>(ids.begin(), ids.begin() + 250))));
  std::vector<FrameMark> greedy_marks;
  std::thread greedy_reader([&] {
    guff::v1::Frame f;
    while (!done.load() && greedy->Read(&f)) greedy_marks.push_back({f.tick(), f.drops()});
  });
  std::atomic<int> snapshots{0};
  std::vector<std::thread> loops;
  for (int i = 0; i < 2; ++i)
    loops.emplace_back([&] {
      auto loop_stub = server.stub();
      while (!done.load()) {
        guff::v1::GetSnapshotRequest req;
        req.set_include_binary(true);
        guff::v1::Snapshot snap;
        if (loop_stub->GetSnapshot(context(30).get(), req, &snap).ok() && !snap.binary().empty()) ++snapshots;
      }
    });

  auto ctx = context(300);
  auto healthy = stub->Stream(ctx.get());
  ASSERT_TRUE(healthy->Write(
      watch_ids(30, guff::v1::POSE_JOINTS_QUANTIZED, std::vector<uint32_t>(ids.begin() + 100, ids.begin() + 150))));
  constexpr int kFrames = 151;  // 150 ticks after the first frame: 5 s of the server's clock
  std::vector<FrameMark> marks;
  guff::v1::Frame f;
  while (static_cast<int>(marks.size()) < kFrames && healthy->Read(&f)) {
    marks.push_back({f.tick(), f.drops()});
    EXPECT_EQ(f.characters_size(), 50);
  }
  guff::v1::ServerInfo info;
  const bool have_info = stub->GetServerInfo(context().get(), {}, &info).ok();
  done.store(true);
  greedy_ctx->TryCancel();
  ctx->TryCancel();
  greedy_reader.join();
  for (auto& t : loops) t.join();
  ASSERT_EQ(static_cast<int>(marks.size()), kFrames) << "the healthy stream ended";

  // The healthy client: a frame on every tick (30 fps at 30 Hz), drops agreeing with the ticks;
  // at most 1.5% lost to its own reader on a loaded machine (the target is >= 29.5 fps).
  uint64_t lost = 0;
  EXPECT_TRUE(on_frame_grid(marks, 1, &lost));
  const uint64_t span = marks.back().tick - marks.front().tick;
  EXPECT_LE(lost * 200, span * 3) << lost << " of " << span << " frames lost";
  EXPECT_GE(snapshots.load(), 2);
  // The greedy client got frames, fewer than one a tick over the same ticks, and its drops say
  // it skipped the others.
  ASSERT_GE(greedy_marks.size(), 2u);
  size_t greedy_in_span = 0;
  for (const FrameMark& m : greedy_marks)
    if (m.tick >= marks.front().tick && m.tick <= marks.back().tick) ++greedy_in_span;
  EXPECT_GT(greedy_in_span, 0u);
  EXPECT_LT(greedy_in_span * 10, span * 9) << greedy_in_span << " frames over " << span << " ticks";
  EXPECT_GT(greedy_marks.back().drops, 0u);
  // The operator sees why: the greedy stream is the costliest, with its skips.
  ASSERT_TRUE(have_info);
  const auto& st = info.stats();
  ASSERT_GE(st.costliest_streams_size(), 2);
  EXPECT_EQ(st.costliest_streams(0).format(), guff::v1::POSE_VERTICES_F32);
  EXPECT_EQ(st.costliest_streams(0).characters(), 250u);
  EXPECT_GT(st.costliest_streams(0).skipped(), 0u);
  EXPECT_GT(st.fair_share_skips(), 0u);
  bool vertices_timed = false;
  for (const auto& c : st.formats())
    if (c.format() == guff::v1::POSE_VERTICES_F32) vertices_timed = c.encodings() > 0 && c.encode_ms() > 0.0;
  EXPECT_TRUE(vertices_timed);
  std::printf(
      "[ fairness: healthy %d frames over ticks %llu..%llu, %llu lost; greedy %zu frames in that span, "
      "%llu skipped in all; %d snapshots; fan-out %.2f ms/tick, %.3f us per character-frame ]\n",
      kFrames, static_cast<unsigned long long>(marks.front().tick), static_cast<unsigned long long>(marks.back().tick),
      static_cast<unsigned long long>(lost), greedy_in_span,
      static_cast<unsigned long long>(st.costliest_streams(0).skipped()), snapshots.load(), st.fan_out_ms(),
      st.fan_out_us_per_character_frame());
  EXPECT_EQ(server.stop(), 0);
}

TEST(ServerFairness, BinarySnapshotsAreRateLimitedPerClient) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  // Calls back to back: a burst of 2, then at most 1 a second. However slow the machine, no more
  // than 2 + (the seconds the calls took, rounded up) succeed, and the refusals say why.
  constexpr int kCalls = 8;
  int ok = 0, refused = 0;
  std::string message;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    guff::v1::GetSnapshotRequest req;
    req.set_include_binary(true);
    guff::v1::Snapshot snap;
    const grpc::Status s = stub->GetSnapshot(context(30).get(), req, &snap);
    if (s.ok()) {
      ++ok;
      EXPECT_FALSE(snap.binary().empty());
    } else {
      ++refused;
      EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
      message = s.error_message();
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(ok, 2);
  EXPECT_LE(ok, 2 + static_cast<int>(std::ceil(seconds * server::limits::kBinarySnapshotsPerSecond)));
  if (seconds < 3.0) {
    EXPECT_GT(refused, 0);
  }
  if (refused > 0) {
    EXPECT_NE(message.find("at most 1 per second per client (a burst of 2)"), std::string::npos) << message;
  }
  // Without the binary: not limited.
  for (int i = 0; i < 5; ++i) {
    guff::v1::Snapshot snap;
    EXPECT_TRUE(stub->GetSnapshot(context().get(), {}, &snap).ok());
  }
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
