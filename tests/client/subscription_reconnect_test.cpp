// guff::client::Subscription's reconnect and stop rules against the real guffd: a restarted server
// on the same port is re-subscribed with every current setting; a refused token stops at once;
// retries give up when told to; stop() is prompt while backing off.
#include <gtest/gtest.h>
#include <signal.h>

#include <fstream>
#include <mutex>
#include <set>
#include <vector>

#include "guff/client/subscription.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

using client::FrameMeta;
using client::Interest;
using client::SubscribeOptions;
using client::Subscription;
using client::SubscriptionState;
using namespace std::chrono_literals;

client::Connection connect_to(const std::string& address, const std::string& token = "") {
  client::ConnectOptions o;
  o.address = address;
  o.token = token;
  auto c = client::Connection::open(o);
  EXPECT_TRUE(c.ok());
  return std::move(*c);
}

std::set<uint32_t> ids_of(const guff::v1::Frame& f) {
  std::set<uint32_t> ids;
  for (const auto& ch : f.characters()) ids.insert(ch.id());
  return ids;
}

// The status callback's calls, in order.
struct StatusLog {
  std::mutex mu;
  std::vector<std::pair<grpc::StatusCode, SubscriptionState>> calls;
  std::function<void(const grpc::Status&, SubscriptionState)> callback() {
    return [this](const grpc::Status& s, SubscriptionState next) {
      std::lock_guard lock(mu);
      calls.emplace_back(s.error_code(), next);
    };
  }
  size_t size() {
    std::lock_guard lock(mu);
    return calls.size();
  }
};

// Kill the server (SIGKILL: no goodbye), start another on the same port: the subscription notices,
// backs off, reconnects by itself and gets frames again in a new session, with the settings it had
// at the end — including the ones changed live — without being told anything.
TEST(SubscriptionReconnect, ARestartedServerOnTheSamePortIsResubscribedWithTheSameSettings) {
  auto first = std::make_unique<Guffd>(std::vector<std::string>{"--demo"});
  const int port = first->port();
  ASSERT_GT(port, 0);
  const std::string address = first->address();
  const client::Connection conn = connect_to(address);
  StatusLog log;
  SubscribeOptions o;
  o.fps = 20;
  o.format = guff::v1::POSE_LOCAL_F32;
  o.queue_frames = 256;
  o.backoff.initial = 0.05;
  o.backoff.max = 0.4;
  o.on_status = log.callback();
  auto made = Subscription::start(conn, o);
  ASSERT_TRUE(made.ok());
  Subscription& sub = **made;
  guff::v1::Frame f;
  FrameMeta meta;
  ASSERT_TRUE(sub.wait_for(f, 60s, &meta));
  EXPECT_EQ(meta.session, 1u);
  EXPECT_EQ(f.fps(), 20.0);
  // Live changes before the restart: they are what the new stream must carry.
  ASSERT_TRUE(sub.set_fps(30));
  ASSERT_TRUE(sub.set_format(guff::v1::POSE_JOINTS_QUANTIZED));
  ASSERT_TRUE(sub.set_interest(Interest::only({4, 2})));
  const auto changed = [](const guff::v1::Frame& x) {
    return x.fps() == 30.0 && ids_of(x) == std::set<uint32_t>{2, 4} &&
           x.characters(0).format() == guff::v1::POSE_JOINTS_QUANTIZED;
  };
  bool seen = false;
  while (!seen && sub.wait_for(f, 60s, &meta)) seen = changed(f);
  ASSERT_TRUE(seen) << "the live changes never showed";
  EXPECT_EQ(meta.session, 1u);

  EXPECT_EQ(first->stop(SIGKILL), 128 + SIGKILL);
  first.reset();
  // The stream's end is seen and retried (the port is closed: every attempt fails fast).
  ASSERT_TRUE(wait_until([&] { return log.size() >= 2; })) << "no retries seen";
  EXPECT_NE(sub.state(), SubscriptionState::kStopped);
  while (sub.poll(f)) {  // frames of the first session still queued
  }
  Guffd second({"--demo", "--listen", "127.0.0.1:" + std::to_string(port)});
  ASSERT_EQ(second.port(), port);
  ASSERT_TRUE(sub.wait_for(f, 60s, &meta)) << "no frame from the restarted server";
  EXPECT_EQ(meta.session, 2u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(changed(f)) << "fps " << f.fps() << ", " << f.characters_size() << " characters";
    EXPECT_EQ(meta.session, 2u);
    EXPECT_EQ(f.drops(), 0u);  // a new stream: its own drop count
    ASSERT_TRUE(sub.wait_for(f, 60s, &meta));
  }
  EXPECT_EQ(sub.state(), SubscriptionState::kStreaming);
  const client::Stats st = sub.stats();
  EXPECT_EQ(st.session, 2u);
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_GE(st.attempts, 3u);              // the first stream, at least one refused attempt, the second stream
  EXPECT_EQ(st.attempts, log.size() + 1);  // every stream but the open one has ended
  {
    std::lock_guard lock(log.mu);
    for (const auto& [code, next] : log.calls) {
      EXPECT_EQ(code, grpc::StatusCode::UNAVAILABLE);
      EXPECT_EQ(next, SubscriptionState::kBackingOff);
    }
  }
  EXPECT_EQ(sub.last_status().error_code(), grpc::StatusCode::UNAVAILABLE);
  sub.stop();
  EXPECT_EQ(log.size(), st.attempts - 1);  // the stream stop() ended is not reported
  EXPECT_EQ(second.stop(), 0);
}

// SIGTERM: the server ends the stream with UNAVAILABLE "guffd is shutting down" — retried too.
TEST(SubscriptionReconnect, AServerShuttingDownIsRetried) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server.address());
  StatusLog log;
  SubscribeOptions o;
  o.on_status = log.callback();
  o.backoff.initial = 0.05;
  auto made = Subscription::start(conn, o);
  ASSERT_TRUE(made.ok());
  guff::v1::Frame f;
  ASSERT_TRUE((*made)->wait_for(f, 60s));
  EXPECT_EQ(server.stop(SIGTERM), 0);
  ASSERT_TRUE(wait_until([&] { return log.size() >= 1; }));
  {
    std::lock_guard lock(log.mu);
    EXPECT_EQ(log.calls[0].first, grpc::StatusCode::UNAVAILABLE);
    EXPECT_EQ(log.calls[0].second, SubscriptionState::kBackingOff);
  }
  (*made)->stop();
  EXPECT_EQ((*made)->state(), SubscriptionState::kStopped);
}

TEST(SubscriptionReconnect, ABadTokenStopsWithUnauthenticatedWithoutRetrying) {
  const std::string dir = temp_dir("subscription");
  { std::ofstream(dir + "/tokens") << "the-token\n"; }
  Guffd server({"--demo", "--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  StatusLog log;
  SubscribeOptions o;
  o.backoff.initial = o.backoff.max = 0.01;  // were it retried, it would be many times over
  o.on_status = log.callback();
  auto bad = Subscription::start(connect_to(server.address(), "wrong"), o);
  ASSERT_TRUE(bad.ok());
  ASSERT_TRUE((*bad)->wait_stopped(60s));
  EXPECT_EQ((*bad)->state(), SubscriptionState::kStopped);
  EXPECT_EQ((*bad)->last_status().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ((*bad)->stats().attempts, 1u);
  EXPECT_EQ((*bad)->stats().frames, 0u);
  guff::v1::Frame f;
  EXPECT_FALSE((*bad)->wait_for(f, 3600s));  // stopped and empty: returns at once
  {
    std::lock_guard lock(log.mu);
    ASSERT_EQ(log.calls.size(), 1u);
    EXPECT_EQ(log.calls[0].first, grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(log.calls[0].second, SubscriptionState::kStopped);
  }
  // The right token streams (so the refusal was the token's).
  auto good = Subscription::start(connect_to(server.address(), "the-token"), SubscribeOptions{});
  ASSERT_TRUE(good.ok());
  ASSERT_TRUE((*good)->wait_for(f, 60s));
  EXPECT_EQ(f.characters_size(), 12);
  (*good)->stop();
  EXPECT_EQ(server.stop(), 0);
}

// Nobody listens on the port: with max_retries 2 it makes exactly three attempts; with reconnect
// off, one.
TEST(SubscriptionReconnect, RetriesGiveUpWhenToldTo) {
  // A port that was just free: a server started and stopped on it.
  std::string address;
  {
    Guffd gone({});
    ASSERT_GT(gone.port(), 0);
    address = gone.address();
    EXPECT_EQ(gone.stop(), 0);
  }
  const client::Connection conn = connect_to(address);
  SubscribeOptions o;
  o.backoff.initial = 0.01;
  o.backoff.max = 0.02;
  o.backoff.max_retries = 2;
  auto limited = Subscription::start(conn, o);
  ASSERT_TRUE(limited.ok());
  ASSERT_TRUE((*limited)->wait_stopped(60s));
  EXPECT_EQ((*limited)->stats().attempts, 3u);
  EXPECT_EQ((*limited)->last_status().error_code(), grpc::StatusCode::UNAVAILABLE);
  o.reconnect = false;
  auto once = Subscription::start(conn, o);
  ASSERT_TRUE(once.ok());
  ASSERT_TRUE((*once)->wait_stopped(60s));
  EXPECT_EQ((*once)->stats().attempts, 1u);
  EXPECT_EQ((*once)->last_status().error_code(), grpc::StatusCode::UNAVAILABLE);
}

// stop() while backing off (an hour's backoff) cancels the wait: it returns at once, not when the
// hour is up; and so does the destructor. No clock is read: a stop() that waited out the backoff
// would outlast ctest's 600 s timeout, which fails the test.
TEST(SubscriptionReconnect, StopIsPromptWhileBackingOff) {
  std::string address;
  {
    Guffd gone({});
    ASSERT_GT(gone.port(), 0);
    address = gone.address();
    EXPECT_EQ(gone.stop(), 0);
  }
  const client::Connection conn = connect_to(address);
  SubscribeOptions o;
  o.backoff.initial = o.backoff.max = 3600;
  o.backoff.jitter = 0;
  for (const bool by_destructor : {false, true}) {
    auto made = Subscription::start(conn, o);
    ASSERT_TRUE(made.ok());
    std::unique_ptr<Subscription> sub = std::move(*made);
    ASSERT_TRUE(wait_until([&] { return sub->state() == SubscriptionState::kBackingOff; }));
    if (by_destructor) {
      sub.reset();
    } else {
      sub->stop();
      EXPECT_EQ(sub->state(), SubscriptionState::kStopped);
      EXPECT_EQ(sub->stats().attempts, 1u);
    }
  }
}

// stop() from inside the frame callback ends the subscription after that callback, with no
// further frame delivered.
TEST(SubscriptionReconnect, StopFromTheCallbackEndsAfterIt) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server.address());
  std::atomic<int> calls{0};
  Subscription* self = nullptr;
  std::mutex mu;
  SubscribeOptions o;
  o.fps = 60;
  auto made = Subscription::start(conn, o, [&](const guff::v1::Frame&, const FrameMeta&) {
    std::lock_guard lock(mu);
    if (++calls >= 3 && self != nullptr) self->stop();
  });
  ASSERT_TRUE(made.ok());
  {
    std::lock_guard lock(mu);
    self = made->get();
  }
  ASSERT_TRUE((*made)->wait_stopped(60s));
  const int at_stop = calls.load();
  EXPECT_GE(at_stop, 3);
  (*made)->stop();  // joins
  EXPECT_EQ(calls.load(), at_stop);
  EXPECT_EQ((*made)->last_status().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
