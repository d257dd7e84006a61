// guff::client::Subscription end to end against the real guffd (tests/net/net_support.h): frames by
// callback and by poll, the queue's bound, live changes, the statistics and what the per-frame path
// allocates. Reconnecting and stopping: subscription_reconnect_test.cpp.
#include "guff/client/subscription.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "net/net_support.h"
#include "support/alloc_counter.h"

namespace guff::test {
namespace {

using client::FrameMeta;
using client::Interest;
using client::SubscribeOptions;
using client::Subscription;
using client::SubscriptionState;
using namespace std::chrono_literals;

client::Connection connect_to(const Guffd& server) {
  client::ConnectOptions o;
  o.address = server.address();
  auto c = client::Connection::open(o);
  EXPECT_TRUE(c.ok());
  return std::move(*c);
}

std::unique_ptr<Subscription> subscribe(const client::Connection& c, SubscribeOptions o,
                                        Subscription::FrameCallback cb = {}) {
  auto s = Subscription::start(c, std::move(o), std::move(cb));
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(*s) : nullptr;
}

// Polls frames until one satisfies `want` (left in `f`); false after the hang guard.
template <class Pred>
bool frame_where(Subscription& s, guff::v1::Frame& f, Pred want, FrameMeta* meta = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline)
    if (s.wait_for(f, 1s, meta) && want(f)) return true;
  return false;
}

std::set<uint32_t> ids_of(const guff::v1::Frame& f) {
  std::set<uint32_t> ids;
  for (const auto& ch : f.characters()) ids.insert(ch.id());
  return ids;
}

TEST(Subscription, DeliversFramesByCallbackOnItsOwnThreadAndCountsThem) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  std::mutex mu;
  std::vector<FrameMark> marks;
  std::set<std::thread::id> threads;
  uint64_t bytes = 0, last_drops = 0;
  std::vector<std::string> bad;
  SubscribeOptions o;
  o.fps = 30;
  o.format = guff::v1::POSE_JOINTS_QUANTIZED;
  auto sub = subscribe(conn, o, [&](const guff::v1::Frame& f, const FrameMeta& m) {
    std::lock_guard lock(mu);
    marks.push_back({f.tick(), f.drops()});
    threads.insert(std::this_thread::get_id());
    bytes += f.ByteSizeLong();
    last_drops = f.drops();
    if (m.wire_bytes != f.ByteSizeLong()) bad.push_back("wire_bytes " + std::to_string(m.wire_bytes));
    if (m.session != 1) bad.push_back("session " + std::to_string(m.session));
    if (m.received_unix_ns < f.sampled_unix_ns()) bad.push_back("received before sampled");
    if (f.fps() != 30.0) bad.push_back("fps " + std::to_string(f.fps()));
    if (f.characters_size() != 12) bad.push_back("characters " + std::to_string(f.characters_size()));
    for (const auto& ch : f.characters())
      if (ch.format() != guff::v1::POSE_JOINTS_QUANTIZED || ch.pose().empty()) bad.push_back("a pose");
  });
  ASSERT_NE(sub, nullptr);
  guff::v1::Frame unused;
  EXPECT_FALSE(sub->poll(unused));  // callback mode has no queue
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard lock(mu);
    return marks.size() >= 20;
  }));
  EXPECT_EQ(sub->state(), SubscriptionState::kStreaming);
  sub->stop();
  EXPECT_EQ(sub->state(), SubscriptionState::kStopped);
  EXPECT_EQ(sub->last_status().error_code(), grpc::StatusCode::CANCELLED);
  std::lock_guard lock(mu);  // no callback runs after stop()
  EXPECT_TRUE(bad.empty()) << bad.front();
  ASSERT_EQ(threads.size(), 1u);
  EXPECT_NE(*threads.begin(), std::this_thread::get_id());
  EXPECT_TRUE(on_frame_grid(marks, 2));  // every second tick of the 60 Hz server
  const client::Stats st = sub->stats();
  EXPECT_EQ(st.frames, marks.size());
  EXPECT_EQ(st.bytes, bytes);
  EXPECT_EQ(st.server_drops, last_drops);
  EXPECT_EQ(st.local_drops, 0u);
  EXPECT_EQ(st.attempts, 1u);
  EXPECT_EQ(st.session, 1u);
  EXPECT_EQ(st.reconnects, 0u);
  EXPECT_EQ(st.stream_fps, 30.0);
  EXPECT_EQ(st.state, SubscriptionState::kStopped);
  EXPECT_EQ(st.latency.samples, marks.size());
  EXPECT_LE(st.latency.p50_ms, st.latency.p90_ms);
  EXPECT_LE(st.latency.p90_ms, st.latency.p99_ms);
  EXPECT_LE(st.latency.p99_ms, st.latency.max_ms);
  EXPECT_GE(st.latency.p50_ms, 0.0);
  EXPECT_GT(st.window_seconds, 0.0);
  EXPECT_GT(st.fps, 0.0);
  EXPECT_GT(st.bytes_per_second, 0.0);
  EXPECT_EQ(server.stop(), 0);
}

TEST(Subscription, DeliversFramesByPollAndAccountsForEveryOne) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  SubscribeOptions o;
  o.fps = 20;
  o.interest = Interest::only({2, 4, 6});
  o.queue_frames = 256;  // room for any stall of this thread: no local drop breaks the grid below
  auto sub = subscribe(conn, o);
  ASSERT_NE(sub, nullptr);
  std::vector<FrameMark> marks;
  guff::v1::Frame f;
  FrameMeta meta;
  uint64_t bytes = 0;
  while (marks.size() < 15 && sub->wait_for(f, 60s, &meta)) {
    marks.push_back({f.tick(), f.drops()});
    bytes += meta.wire_bytes;
    EXPECT_EQ(meta.wire_bytes, f.ByteSizeLong());
    EXPECT_EQ(meta.session, 1u);
    EXPECT_EQ(f.fps(), 20.0);
    EXPECT_EQ(ids_of(f), (std::set<uint32_t>{2, 4, 6}));
  }
  ASSERT_EQ(marks.size(), 15u);
  EXPECT_TRUE(on_frame_grid(marks, 3));
  sub->stop();
  // The frames that arrived before the stop stay queued; after them wait_for returns at once.
  size_t drained = 0;
  while (sub->poll(f, &meta)) {
    bytes += meta.wire_bytes;
    ++drained;
  }
  EXPECT_FALSE(sub->wait_for(f, 3600s));
  const client::Stats st = sub->stats();
  EXPECT_EQ(st.frames, marks.size() + drained);
  EXPECT_EQ(st.local_drops, 0u);
  EXPECT_EQ(st.queued, 0u);
  EXPECT_EQ(st.bytes, bytes);
  EXPECT_EQ(server.stop(), 0);
}

// A queue of 2 that nobody polls keeps the newest two frames and counts every other one as a local
// drop: frames = local drops + queued, exactly.
TEST(Subscription, AFullQueueDropsTheOldestFrameAndCountsIt) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  SubscribeOptions o;
  o.fps = 60;
  o.queue_frames = 2;
  auto sub = subscribe(conn, o);
  ASSERT_NE(sub, nullptr);
  ASSERT_TRUE(wait_until([&] { return sub->stats().frames >= 12; }));
  sub->stop();
  const client::Stats st = sub->stats();
  EXPECT_EQ(st.queued, 2u);
  EXPECT_EQ(st.local_drops, st.frames - 2);
  guff::v1::Frame a, b, c;
  FrameMeta ma, mb;
  ASSERT_TRUE(sub->poll(a, &ma));
  ASSERT_TRUE(sub->poll(b, &mb));
  EXPECT_FALSE(sub->poll(c));
  // The two kept are the last two received, in order.
  EXPECT_GT(b.tick(), a.tick());
  EXPECT_GE(mb.received_steady_ns, ma.received_steady_ns);
  EXPECT_EQ(server.stop(), 0);
}

// fps, format and interest change on the open stream, each by a report carrying only that
// setting: the others stay as they were (the frames show all three).
TEST(Subscription, LiveChangesTakeEffectAndKeepTheOtherSettings) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  SubscribeOptions o;
  o.fps = 30;
  o.queue_frames = 256;
  auto sub = subscribe(conn, o);
  ASSERT_NE(sub, nullptr);
  guff::v1::Frame f;
  FrameMeta meta;
  ASSERT_TRUE(sub->wait_for(f, 60s, &meta));
  EXPECT_EQ(f.fps(), 30.0);
  EXPECT_EQ(f.characters_size(), 12);
  for (const auto& ch : f.characters()) EXPECT_EQ(ch.format(), guff::v1::POSE_NONE);

  // fps: frames at 20 fps, on the 3-tick grid, the format still none.
  ASSERT_TRUE(sub->set_fps(20));
  ASSERT_TRUE(frame_where(*sub, f, [](const guff::v1::Frame& x) { return x.fps() == 20.0; }));
  uint64_t prev = f.tick();
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(sub->wait_for(f, 60s));
    EXPECT_EQ(f.fps(), 20.0);
    EXPECT_EQ(f.tick() % 3, 0u) << f.tick();
    EXPECT_GT(f.tick(), prev);
    prev = f.tick();
    EXPECT_EQ(f.characters_size(), 12);
    for (const auto& ch : f.characters()) EXPECT_EQ(ch.format(), guff::v1::POSE_NONE);
  }

  // format: quantized poses, still at 20 fps (the report's fps 0 kept the rate), all characters.
  ASSERT_TRUE(sub->set_format(guff::v1::POSE_JOINTS_QUANTIZED));
  ASSERT_TRUE(frame_where(*sub, f, [](const guff::v1::Frame& x) {
    return x.characters_size() > 0 && x.characters(0).format() == guff::v1::POSE_JOINTS_QUANTIZED;
  }));
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(sub->wait_for(f, 60s));
    EXPECT_EQ(f.fps(), 20.0);
    EXPECT_EQ(f.characters_size(), 12);
    for (const auto& ch : f.characters()) {
      EXPECT_EQ(ch.format(), guff::v1::POSE_JOINTS_QUANTIZED);
      EXPECT_FALSE(ch.pose().empty());
    }
  }

  // interest: only 3 and 5, still quantized at 20 fps; then a sphere holding the whole demo.
  ASSERT_TRUE(sub->set_interest(Interest::only({5, 3})));
  ASSERT_TRUE(frame_where(*sub, f, [](const guff::v1::Frame& x) { return x.characters_size() == 2; }));
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(sub->wait_for(f, 60s));
    EXPECT_EQ(ids_of(f), (std::set<uint32_t>{3, 5}));
    EXPECT_EQ(f.fps(), 20.0);
    for (const auto& ch : f.characters()) EXPECT_EQ(ch.format(), guff::v1::POSE_JOINTS_QUANTIZED);
  }
  ASSERT_TRUE(sub->set_interest(Interest::sphere(0, 0, 0, 1e6f)));
  ASSERT_TRUE(frame_where(*sub, f, [](const guff::v1::Frame& x) { return x.characters_size() == 12; }));
  EXPECT_EQ(f.fps(), 20.0);

  // What the protocol refuses is refused here, and changes nothing.
  EXPECT_FALSE(sub->set_fps(0));
  EXPECT_FALSE(sub->set_fps(std::nan("")));
  EXPECT_FALSE(sub->set_fps(1001));
  EXPECT_FALSE(sub->set_interest(Interest::sphere(0, 0, 0, -1)));
  EXPECT_FALSE(sub->set_interest(Interest::only(std::vector<uint32_t>(client::kMaxInterestIds + 1, 1))));
  EXPECT_FALSE(sub->set_format(static_cast<guff::v1::PoseFormat>(99)));
  const client::StreamSettings s = sub->settings();
  EXPECT_EQ(s.fps, 20.0);
  EXPECT_EQ(s.format, guff::v1::POSE_JOINTS_QUANTIZED);
  EXPECT_EQ(s.interest, Interest::sphere(0, 0, 0, 1e6f));
  EXPECT_EQ(sub->state(), SubscriptionState::kStreaming);  // no refused value reached the server
  EXPECT_EQ(sub->stats().attempts, 1u);
  sub->stop();
  EXPECT_EQ(server.stop(), 0);
}

TEST(Subscription, StartRefusesBadOptions) {
  client::ConnectOptions co;
  auto conn = client::Connection::open(co);
  ASSERT_TRUE(conn.ok());
  const auto refused = [&](SubscribeOptions o, const std::string& what) {
    auto s = Subscription::start(*conn, std::move(o));
    if (s.ok()) return ::testing::AssertionFailure() << "started";
    if (s.error().message.find(what) == std::string::npos) return ::testing::AssertionFailure() << s.error().message;
    return ::testing::AssertionSuccess();
  };
  SubscribeOptions o;
  o.fps = 0;
  EXPECT_TRUE(refused(o, "fps must be"));
  o = {};
  o.interest = Interest::sphere(0, 0, 0, 0);
  EXPECT_TRUE(refused(o, "interest"));
  o = {};
  o.format = static_cast<guff::v1::PoseFormat>(42);
  EXPECT_TRUE(refused(o, "unknown pose format 42"));
  o = {};
  o.queue_frames = 0;
  EXPECT_TRUE(refused(o, "queue_frames"));
  o = {};
  o.backoff.multiplier = 0.5;
  EXPECT_TRUE(refused(o, "backoff"));
  o = {};
  o.backoff.jitter = 1.0;
  EXPECT_TRUE(refused(o, "backoff"));
  o = {};
  o.stats_window = 0;
  EXPECT_TRUE(refused(o, "stats_window"));
}

// A callback that blocks stops the reading: the server, finding the stream's write still in
// flight, drops frames for it, and the statistics see exactly what the frames said.
TEST(Subscription, ABlockedCallbackMakesTheServerDropAndTheStatsAgree) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const auto server_tick = [&] {
    guff::v1::ServerInfo info;
    return stub->GetServerInfo(context().get(), {}, &info).ok() ? info.stats().tick() : 0;
  };
  const client::Connection conn = connect_to(server);
  std::mutex mu;
  std::condition_variable cv;
  bool release = false;
  std::vector<FrameMark> marks;
  uint64_t bytes = 0;
  SubscribeOptions o;
  o.fps = 60;
  o.format = guff::v1::POSE_VERTICES_F32;  // ~1.3 MB a frame: the transport's windows fill at once
  auto sub = subscribe(conn, o, [&](const guff::v1::Frame& f, const FrameMeta& m) {
    std::unique_lock lock(mu);
    marks.push_back({f.tick(), f.drops()});
    bytes += m.wire_bytes;
    cv.notify_all();
    if (marks.size() == 3) cv.wait(lock, [&] { return release; });
  });
  ASSERT_NE(sub, nullptr);
  {
    std::unique_lock lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, 60s, [&] { return marks.size() >= 3; }));
  }
  // 120 server ticks (120 frames offered) while the callback holds the third frame.
  const uint64_t from = server_tick();
  ASSERT_GT(from, 0u);
  ASSERT_TRUE(wait_until([&] { return server_tick() >= from + 120; }));
  {
    std::lock_guard lock(mu);
    release = true;
  }
  cv.notify_all();
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard lock(mu);
    return marks.size() >= 23;
  }));
  sub->stop();
  std::lock_guard lock(mu);
  uint64_t lost = 0;
  EXPECT_TRUE(on_frame_grid(marks, 1, &lost));
  // Of the frames offered meanwhile (one a tick, fewer when a loaded server falls behind: ~1.3 MB
  // each) the transport held a few at most; the server dropped the others, and said so (on_frame_grid
  // checked each frame's drops against its tick).
  EXPECT_GT(marks.back().drops, 0u);
  const client::Stats st = sub->stats();
  EXPECT_EQ(st.frames, marks.size());
  EXPECT_EQ(st.bytes, bytes);
  EXPECT_EQ(st.server_drops, marks.back().drops);
  EXPECT_EQ(st.local_drops, 0u);
  std::printf("[ blocked callback: %zu frames, server drops %llu, %llu frames lost by the ticks ]\n", marks.size(),
              static_cast<unsigned long long>(st.server_drops), static_cast<unsigned long long>(lost));
  EXPECT_EQ(server.stop(), 0);
}

// Poll mode with swap: after warm-up, the application's side of every frame — wait_for/poll into
// its own Frame and stats() — allocates nothing. (The library thread's Read is measured below.)
TEST(Subscription, PollingWithSwapAllocatesNothingAfterWarmUp) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  SubscribeOptions o;
  o.fps = 60;
  o.format = guff::v1::POSE_JOINTS_QUANTIZED;
  o.queue_frames = 8;
  auto sub = subscribe(conn, o);
  ASSERT_NE(sub, nullptr);
  guff::v1::Frame f;
  FrameMeta meta;
  for (int k = 0; k < 60; ++k) ASSERT_TRUE(sub->wait_for(f, 60s, &meta)) << "warm-up frame " << k;
  constexpr int kFrames = 120;
  std::vector<uint64_t> ticks(kFrames, 0);
  std::vector<size_t> sizes(kFrames, 0);
  size_t got = 0, counted = 0, largest = 0;
  uint64_t sum = 0;
  {
    AllocationCounter counter;
    for (int k = 0; k < kFrames; ++k) {
      if (!sub->wait_for(f, 60s, &meta)) break;
      ticks[static_cast<size_t>(k)] = f.tick();
      sizes[static_cast<size_t>(k)] = static_cast<size_t>(f.characters_size());
      const client::Stats st = sub->stats();
      sum += st.frames;
      ++got;
    }
    counted = counter.count();
    largest = counter.largest();
  }
  ASSERT_EQ(got, static_cast<size_t>(kFrames));
  EXPECT_EQ(counted, 0u) << "largest " << largest << " bytes";
  EXPECT_GT(sum, 0u);
  for (int k = 1; k < kFrames; ++k) EXPECT_GT(ticks[static_cast<size_t>(k)], ticks[static_cast<size_t>(k - 1)]);
  for (size_t n : sizes) EXPECT_EQ(n, 12u);
  sub->stop();
  // The counter counts (so the zero above means something): a copy of a frame allocates.
  AllocationCounter control;
  guff::v1::Frame copy = f;
  asm volatile("" : : "g"(&copy) : "memory");
  EXPECT_GE(control.count(), 1u);
  EXPECT_EQ(server.stop(), 0);
}

// What the library thread allocates per frame, gRPC's Read included: counted on that thread from
// inside the callback (a counter made at one frame, read 120 frames later), against the same count
// for a bare gRPC Read loop of the same stream on this thread. Read allocates by itself: gRPC's
// internals, and the Protobuf parse (protobuf 3.21's generated Clear() deletes each
// CharacterFrame's `position` sub-message, and the parse makes it again: one per character). The
// subscription's own work per frame — meta, statistics, the callback — must add nothing to that.
TEST(Subscription, TheLibraryThreadAllocatesNothingBeyondGrpcsRead) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  constexpr size_t kWarm = 30, kCounted = 120;
  // The bare loop: the stub's Read into one reused Frame.
  size_t bare = 0;
  {
    auto stub = server.stub();
    auto ctx = context(120);
    auto stream = stub->Stream(ctx.get());
    ASSERT_TRUE(stream->Write(report(60, guff::v1::POSE_JOINTS_QUANTIZED)));
    guff::v1::Frame f;
    for (size_t k = 0; k < kWarm; ++k) ASSERT_TRUE(stream->Read(&f));
    AllocationCounter counter;
    for (size_t k = 0; k < kCounted; ++k) ASSERT_TRUE(stream->Read(&f));
    bare = counter.count();
    EXPECT_EQ(f.characters_size(), 12);
    ctx->TryCancel();
  }
  const client::Connection conn = connect_to(server);
  std::unique_ptr<AllocationCounter> thread_counter;
  size_t lib = 0, lib_largest = 0, in_callback = 0, n = 0;
  std::atomic<bool> done{false};
  std::vector<uint64_t> ticks(kCounted + 1, 0);
  std::vector<int> sizes(kCounted + 1, 0);
  SubscribeOptions o;
  o.fps = 60;
  o.format = guff::v1::POSE_JOINTS_QUANTIZED;
  auto sub = subscribe(conn, o, [&](const guff::v1::Frame& f, const FrameMeta&) {
    if (done.load()) return;
    ++n;
    if (n == kWarm) thread_counter = std::make_unique<AllocationCounter>();
    if (n >= kWarm) {
      AllocationCounter mine;  // the test's own part (nested: the outer counter sees it too)
      ticks[n - kWarm] = f.tick();
      sizes[n - kWarm] = f.characters_size();
      in_callback += mine.count();
    }
    if (n == kWarm + kCounted) {
      lib = thread_counter->count();
      lib_largest = thread_counter->largest();
      thread_counter.reset();
      done = true;
    }
  });
  ASSERT_NE(sub, nullptr);
  ASSERT_TRUE(wait_until([&] { return done.load(); }));
  sub->stop();
  EXPECT_EQ(in_callback, 0u);
  for (size_t k = 1; k <= kCounted; ++k) EXPECT_GT(ticks[k], ticks[k - 1]);
  for (int c : sizes) EXPECT_EQ(c, 12);
  const auto per = [&](size_t count) { return static_cast<double>(count) / static_cast<double>(kCounted); };
  std::printf(
      "[ per Read of a 12-character quantized frame: bare gRPC loop %.2f allocations, the subscription's "
      "library thread %.2f (largest %zu bytes) ]\n",
      per(bare), per(lib), lib_largest);
  // One allocation a frame in our path would add kCounted; the slack is gRPC's occasional own work
  // (pings, window updates) differing between the two runs.
  EXPECT_LE(lib, bare + kCounted / 2) << "bare " << bare << ", library thread " << lib;
  EXPECT_GT(bare, 0u);  // the counter counts on these threads (Read allocates, as said above)
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
