// Bandwidth budgets (ClientReport.max_kbps) in the publisher, tick by tick over a real World of
// sample soldiers: the budget holds over every second, near characters keep their rate and far
// ones degrade, a state change goes first, every frame accounts for the whole interest, deltas
// stay deltas (a character's baseline is its own last record the client holds) and a warm
// budgeted publish allocates nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <vector>

#include "guff/client/delta.h"
#include "guff/wire/joints_delta_codec.h"
#include "publisher.h"
#include "server/publisher_fixture.h"
#include "server_limits.h"

namespace guff::test {
namespace {

using server::Interest;
using server::StreamDesc;
using namespace publisher_fixture;

// Each frame a stream got: its wire size, its characters and its deferred ids.
struct Seen {
  uint64_t tick;
  size_t bytes;
  std::vector<uint32_t> sent, deferred;
  uint32_t max_kbps;
  float budget_kbps;
};

Seen seen(const RecordingSink& sink, size_t stream) {
  const v1::Frame& f = sink.last(stream);
  Seen s{f.tick(), sink.bytes(stream).size(), ids_of(f), {}, f.max_kbps(), f.budget_kbps()};
  uint32_t id = 0;
  for (uint32_t gap : f.deferred_id_gaps()) {
    EXPECT_TRUE(gap > 0 || s.deferred.empty()) << "ascending, each once";
    s.deferred.push_back(id += gap);
  }
  return s;
}

// A stream looking along +X from the origin: the soldiers stand at 0, 100, 200... on that line.
StreamDesc budgeted(double fps, PoseFormat format, uint32_t kbps) {
  StreamDesc d = stream(fps, format);
  d.settings.max_kbps = kbps;
  d.settings.decodes_every_frame = true;
  d.settings.has_view = true;
  d.settings.eye = Vec3(-50.0f, 0.0f, 0.0f);
  d.settings.forward = Vec3(1.0f, 0.0f, 0.0f);
  d.settings.cos_half_angle = 0.5f;
  return d;
}

// `n` soldiers on a line along +X (100 apart) spawned 7 ticks apart, so that their state
// machines do not change state all on the same tick (a budget sends changes first).
void spawn_spread(Bench& b, int n, const char* state) {
  for (int i = 0; i < n; ++i) {
    world::SpawnParams p;
    p.position = Vec3(100.0f * static_cast<float>(i), 0.0f, 0.0f);
    p.state = state;
    auto id = b.world.spawn("soldier", p);
    ASSERT_TRUE(id.ok());
    b.ids.push_back(*id);
    for (int t = 0; t < 7; ++t) b.world.tick(1.0 / kTickRate);
  }
}

// Runs `frames` frames of every 30 fps stream (two 60 Hz ticks each), the transport writing every
// frame at once; returns each stream's frames.
std::vector<std::vector<Seen>> run(Bench& b, std::vector<StreamDesc>& streams, int frames,
                                   std::vector<client::DeltaResolver>* resolvers = nullptr) {
  RecordingSink sink(streams.size());
  std::vector<std::vector<Seen>> out(streams.size());
  for (int t = 0; t < 2 * frames - 1; ++t) {  // (the first tick is due)
    b.step(streams, sink);
    for (size_t k = 0; k < streams.size(); ++k) {
      if (sink.ticks(k).empty() || sink.ticks(k).back() != b.world.tick_count()) continue;
      out[k].push_back(seen(sink, k));
      streams[k].written_tick = b.world.tick_count();
      if (resolvers != nullptr) {
        v1::Frame copy = sink.last(k);
        const client::DeltaResolution r = (*resolvers)[k].resolve(copy);
        EXPECT_EQ(r.unresolved, 0u) << "stream " << k << " tick " << copy.tick();
        EXPECT_FALSE(r.missing);
      }
    }
  }
  return out;
}

TEST(PublisherBudget, HoldsOverEverySecondNearKeepFullRateFarDegrade) {
  Bench b(0, 1);
  spawn_spread(b, 50, "idle");  // (they stay where they are: near stays near)
  constexpr uint32_t kKbps = 300;
  std::vector<StreamDesc> streams = {budgeted(30, v1::POSE_JOINTS_QUANTIZED_DELTA, kKbps),
                                     stream(30, v1::POSE_JOINTS_QUANTIZED_DELTA)};
  streams[1].settings.decodes_every_frame = true;
  std::vector<client::DeltaResolver> resolvers(2);
  const auto frames = run(b, streams, 150, &resolvers);  // 5 s
  ASSERT_EQ(frames[0].size(), 150u);
  ASSERT_EQ(frames[1].size(), 150u);
  const std::set<uint32_t> all(b.ids.begin(), b.ids.end());
  const double budget = kKbps * 125.0;  // bytes per second
  // The unbudgeted stream needs about three times the budget: it binds.
  size_t unbudgeted = 0;
  for (const Seen& s : frames[1]) unbudgeted += s.bytes + server::limits::kFramingBytes;
  EXPECT_GT(static_cast<double>(unbudgeted) / 5.0, 2.0 * budget);
  std::map<uint32_t, std::vector<size_t>> sent_in;  // id -> frame numbers it was sent in
  std::vector<size_t> cost;
  for (size_t i = 0; i < frames[0].size(); ++i) {
    const Seen& s = frames[0][i];
    cost.push_back(s.bytes + server::limits::kFramingBytes);
    EXPECT_EQ(s.max_kbps, kKbps);
    EXPECT_TRUE(std::is_sorted(s.deferred.begin(), s.deferred.end()));
    std::set<uint32_t> both(s.sent.begin(), s.sent.end());
    EXPECT_EQ(both.size(), s.sent.size());
    for (uint32_t id : s.deferred) EXPECT_TRUE(both.insert(id).second) << "sent and deferred: " << id;
    EXPECT_EQ(both, all) << "frame " << i << ": the frame accounts for every character of the interest";
    for (uint32_t id : s.sent) sent_in[id].push_back(i);
    if (i >= 31) {  // Frame.budget_kbps: the second before the frame, as the frames themselves add up
      double last_second = 0.0;
      for (size_t j = i - 30; j < i; ++j) last_second += static_cast<double>(cost[j]);
      EXPECT_NEAR(s.budget_kbps, last_second * 8.0 / 1000.0, 0.01 * kKbps) << i;
    }
  }
  // Every window of 30 frames (one second at 30 fps) within 5 % of the budget; and it is used.
  for (size_t i = 0; i + 30 <= cost.size(); ++i) {
    size_t sum = 0;
    for (size_t j = i; j < i + 30; ++j) sum += cost[j];
    EXPECT_LE(static_cast<double>(sum), 1.05 * budget) << "the second from frame " << i;
    if (i >= 30) {
      EXPECT_GE(static_cast<double>(sum), 0.85 * budget) << "the second from frame " << i;
    }
  }
  // Near characters at (almost) every frame, far ones less often but at least once a second.
  // (Measured after the first second: a new stream sends every character once first, nearest
  // first, since a new character counts as a change.)
  const auto rate = [&](size_t i) {
    const std::vector<size_t>& at = sent_in[b.ids[i]];
    return static_cast<double>(std::count_if(at.begin(), at.end(), [](size_t f) { return f >= 30; })) / 120.0;
  };
  // The rate falls with distance (within 3 % of a frame per frame, the accumulator's rounding);
  // far characters are still sent at least every 12 frames (keep-alive: before their baseline
  // leaves the 16-frame history).
  for (size_t i = 0; i < 2; ++i) EXPECT_GE(rate(i), 0.95) << "near character " << i;
  for (size_t i = 0; i < 50; ++i)
    for (size_t j = i + 1; j < 50; ++j) EXPECT_GE(rate(i) + 0.03, rate(j)) << i << " nearer than " << j;
  EXPECT_GT(rate(5), 2.0 * rate(45));
  for (size_t i = 0; i < 50; ++i) {
    const std::vector<size_t>& at = sent_in[b.ids[i]];
    ASSERT_FALSE(at.empty());
    for (size_t j = 1; j < at.size(); ++j) {
      if (at[j] > 30) {
        EXPECT_LE(at[j] - at[j - 1], 12u) << "character " << i << " at frame " << at[j];
      }
    }
  }
  // Deltas stay deltas: a deferred character's baseline is its own last record the client holds.
  const double deltas = static_cast<double>(streams[0].delta.deltas);
  EXPECT_GT(deltas / static_cast<double>(streams[0].delta.deltas + streams[0].delta.keys), 0.9)
      << streams[0].delta.keys << " keys";
}

// A character whose state, sequence or following sequence changed is sent before every unchanged
// one: until the far character's forced change is sent, every frame sends only changed characters
// (the others' own changes, or new ones), and it is sent within a few frames.
TEST(PublisherBudget, AStateChangeGoesFirstAndIsNeverLost) {
  Bench b(0, 1);
  spawn_spread(b, 50, "patrol");
  std::vector<StreamDesc> streams = {budgeted(30, v1::POSE_STATE, 160)};
  RecordingSink sink(1);
  struct Discrete {
    uint32_t state, sequence;
    int32_t following;
    bool operator==(const Discrete&) const = default;
  };
  std::map<uint32_t, Discrete> last;  // each character's discrete state as last sent
  const auto frame = [&](bool* only_changes) {
    for (const auto& c : sink.last(0).characters()) {
      const Discrete d{c.state_index(), c.sequence_index(), c.following_index()};
      const auto it = last.find(c.id());
      if (it != last.end() && it->second == d) *only_changes = false;
      last[c.id()] = d;
    }
  };
  for (int t = 0; t < 600 && last.size() < 50; ++t) {  // settle: every character sent at least once
    b.step(streams, sink);
    streams[0].ack_tick = sink.ticks(0).back();
    bool ignored = true;
    if (sink.ticks(0).back() == b.world.tick_count()) frame(&ignored);
  }
  ASSERT_EQ(last.size(), 50u);
  // The farthest character, out of view, is made to flee.
  const world::CharacterId far = b.ids.back();
  ASSERT_TRUE(b.world.force_state(far, "flee"));
  const uint32_t flee = static_cast<uint32_t>(b.world.view(far).type->fsm().find_state("flee"));
  int frames = 0;
  bool sent = false;
  size_t deferred = 0;
  while (!sent && frames < 10) {
    b.step(streams, sink);
    if (sink.ticks(0).back() != b.world.tick_count()) continue;
    ++frames;
    streams[0].ack_tick = sink.ticks(0).back();
    const Seen s = seen(sink, 0);
    deferred = std::max(deferred, s.deferred.size());
    sent = std::find(s.sent.begin(), s.sent.end(), far) != s.sent.end();
    bool only_changes = true;
    frame(&only_changes);
    if (!sent) {  // (the frame that sends it may fill up with others after it)
      EXPECT_TRUE(only_changes) << "frame " << frames << ": an unchanged character went before the change";
    }
  }
  EXPECT_TRUE(sent) << "the change was not sent within 10 frames";
  EXPECT_EQ(last[far].state, flee);
  EXPECT_GT(deferred, 25u) << "the budget binds";
}

TEST(PublisherBudget, ABudgetThatDoesNotBindSendsEveryCharacterEveryFrame) {
  Bench b(20, 1, "patrol");
  std::vector<StreamDesc> streams = {budgeted(30, v1::POSE_JOINTS_QUANTIZED, server::limits::kMaxBudgetKbps)};
  const auto frames = run(b, streams, 30);
  ASSERT_EQ(frames[0].size(), 30u);
  for (const Seen& s : frames[0]) {
    EXPECT_EQ(s.sent.size(), 20u);
    EXPECT_TRUE(s.deferred.empty());
    EXPECT_EQ(s.max_kbps, server::limits::kMaxBudgetKbps);
  }
}

TEST(PublisherBudget, AWarmBudgetedPublishAllocatesNothing) {
  Bench b(40, 2, "patrol");
  std::vector<StreamDesc> streams = {budgeted(30, v1::POSE_JOINTS_QUANTIZED_DELTA, 200),
                                     budgeted(60, v1::POSE_STATE, 100), budgeted(30, v1::POSE_JOINTS_QUANTIZED, 400)};
  streams[2].settings.interest.kind = Interest::Kind::kRadius;
  streams[2].settings.interest.radius = 2500.0f;
  streams[2].settings.has_view = false;
  RecordingSink sink(streams.size());
  const auto acknowledge = [&] {
    for (size_t k = 0; k < streams.size(); ++k)
      if (!sink.ticks(k).empty()) streams[k].ack_tick = streams[k].written_tick = sink.ticks(k).back();
  };
  PoolCounters counters(b.pool);
  // Warm-up: first a budget that does not bind (every buffer sized for frames of the whole
  // interest), then the budgets for as long again as the measurement.
  std::vector<uint32_t> budgets;
  for (StreamDesc& s : streams) {
    budgets.push_back(s.settings.max_kbps);
    s.settings.max_kbps = server::limits::kMaxBudgetKbps;
  }
  for (int t = 0; t < 240; ++t) {
    if (t == 60)
      for (size_t k = 0; k < streams.size(); ++k) streams[k].settings.max_kbps = budgets[k];
    acknowledge();
    b.step(streams, sink);
  }
  EXPECT_EQ(count_warm_allocations(b, streams, sink, counters, 240, acknowledge), 0u);
  for (const StreamDesc& s : streams) EXPECT_GT(s.schedule.deferred, 0u) << "every budget binds";
}

// docs/wire-format.md's example of Frame.deferred_id_gaps: ids 4, 5, 6, 200 on the wire.
TEST(PublisherBudget, TheDocumentedDeferredExampleIsTheWireBytes) {
  v1::Frame f;
  for (uint32_t gap : {4u, 1u, 1u, 194u}) f.add_deferred_id_gaps(gap);
  const std::string bytes = f.SerializeAsString();
  EXPECT_EQ(bytes, std::string("\x3A\x05\x04\x01\x01\xC2\x01", 7));
  v1::Frame unpacked;  // one (tag 7, varint) per value parses to the same gaps
  ASSERT_TRUE(unpacked.ParseFromString(std::string("\x38\x04\x38\x01\x38\x01\x38\xC2\x01", 9)));
  EXPECT_EQ(std::vector<uint32_t>(unpacked.deferred_id_gaps().begin(), unpacked.deferred_id_gaps().end()),
            (std::vector<uint32_t>{4, 1, 1, 194}));
}

}  // namespace
}  // namespace guff::test
