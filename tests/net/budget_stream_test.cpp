// Bandwidth budgets against the real guffd (docs/network.md "Bandwidth budget"): a Subscription
// with max_kbps gets frames that say the budget, account for every character of the interest
// (sent or deferred), stay within 5 % of the budget over every second of server time, decode
// every character now and then, and send the near ones more often; guff load and guff watch say it.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>

#include "guff/client/pose.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

std::vector<uint32_t> spawn_line(guff::v1::Guff::Stub& stub, int n) {
  std::vector<uint32_t> ids;
  for (int i = 0; i < n; ++i) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.set_state("idle");
    req.mutable_position()->set_x(100.0f * static_cast<float>(i));
    guff::v1::SpawnReply reply;
    EXPECT_TRUE(stub.Spawn(context().get(), req, &reply).ok());
    ids.push_back(reply.id());
  }
  return ids;
}

std::vector<uint32_t> deferred_of(const guff::v1::Frame& f) {
  std::vector<uint32_t> out;
  uint32_t id = 0;
  for (uint32_t gap : f.deferred_id_gaps()) out.push_back(id += gap);
  return out;
}

TEST(BudgetStream, ASubscriptionGetsEveryCharacterWithinItsBudget) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const std::vector<uint32_t> ids = spawn_line(*stub, 40);
  guff::v1::ListTypesReply list;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &list).ok());
  auto types = client::TypeTable::build(list);
  ASSERT_TRUE(types.ok());
  client::ConnectOptions co;
  co.address = server.address();
  auto conn = client::Connection::open(co);
  ASSERT_TRUE(conn.ok());
  constexpr uint32_t kKbps = 160;  // about a quarter of what the 40 soldiers need in deltas at 30 fps
  client::SubscribeOptions o;
  o.fps = 30.0;
  o.format = guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
  o.interest = client::Interest::only(ids);
  o.max_kbps = kKbps;
  o.view = client::View{{-50.0f, 0.0f, 0.0f}, {1.0f, 0.0f, 0.0f}, 1.0f};
  o.queue_frames = 512;
  auto sub = client::Subscription::start(*conn, o);
  ASSERT_TRUE(sub.ok()) << sub.error().to_string();
  client::PoseDecoder decoder;
  const std::set<uint32_t> all(ids.begin(), ids.end());
  std::map<uint32_t, size_t> decoded;           // id -> frames it was decoded in
  std::vector<std::pair<double, size_t>> cost;  // (server time, bytes with framing)
  guff::v1::Frame f;
  client::FrameMeta meta;
  constexpr size_t kFrames = 150;  // 5 s
  for (size_t n = 0; n < kFrames; ++n) {
    ASSERT_TRUE((*sub)->wait_for(f, std::chrono::seconds(30), &meta)) << "frame " << n;
    EXPECT_EQ(f.max_kbps(), kKbps);
    cost.emplace_back(f.server_time(), meta.wire_bytes + 14);
    std::set<uint32_t> both;
    for (const auto& c : f.characters()) {
      EXPECT_TRUE(both.insert(c.id()).second);
      ASSERT_EQ(decoder.decode(*types, c), client::DecodeStatus::kOk) << "frame " << n << " id " << c.id();
      if (n >= 30) ++decoded[c.id()];
    }
    for (uint32_t id : deferred_of(f)) EXPECT_TRUE(both.insert(id).second) << "sent and deferred: " << id;
    EXPECT_EQ(both, all) << "frame " << n;
  }
  (*sub)->stop();
  EXPECT_EQ((*sub)->stats().reconnects, 0u);
  // Every second of server time (frames sampled in [t, t + 1)) within 5 % of the budget.
  double worst = 0.0;
  for (size_t i = 0; i < cost.size(); ++i) {
    double sum = 0.0;
    for (size_t j = i; j < cost.size() && cost[j].first < cost[i].first + 1.0 - 1e-6; ++j)
      sum += double(cost[j].second);
    if (cost.back().first >= cost[i].first + 1.0) worst = std::max(worst, sum);
  }
  EXPECT_LE(worst, 1.05 * kKbps * 125.0);
  EXPECT_GT(worst, 0.8 * kKbps * 125.0) << "the budget binds and is used";
  // Every character decoded in the last 4 s; the nearest far more often than the farthest.
  for (uint32_t id : ids) EXPECT_GT(decoded[id], 0u) << id;
  // (All 40 change sequence together now and then, and changes go first; the far ones are kept
  // alive, a delta every 11 frames.)
  EXPECT_GE(decoded[ids.front()], 70u);
  EXPECT_GT(decoded[ids.front()], 3 * decoded[ids.back()]);
  std::printf("[ budget   ] %u kbit/s: worst second %.1f kbit/s; nearest sent in %zu of 120 frames, farthest in %zu\n",
              kKbps, worst * 8.0 / 1000.0, decoded[ids.front()], decoded[ids.back()]);
  EXPECT_EQ(server.stop(), 0);
}

TEST(BudgetStream, LoadAndWatchReportTheBudget) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  spawn_line(*server.stub(), 30);
  const std::string guff = std::string(GUFF_BIN_DIR) + "/guff ";
  const std::string at = " --server " + server.address();
  std::string out, err;
  ASSERT_EQ(run_command(guff +
                            "load --json --clients 1 --fps 30 --seconds 2 --format delta "
                            "--max-kbps 64" +
                            at,
                        &out, &err),
            0)
      << err;
  for (const char* key : {"\"max_kbps\": 64", "\"server_budget_kbps\": ", "\"deferred_per_frame\": ", "\"errors\": 0",
                          "\"pose_step\": {\"mean\": "})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  const auto number = [&](const char* key) {
    const auto at_key = out.find(key);
    return at_key == std::string::npos ? -1.0 : std::stod(out.substr(at_key + std::strlen(key)));
  };
  EXPECT_LE(number("\"kbit_per_second_per_client\": "), 64.0 * 1.05) << out;
  EXPECT_GT(number("\"deferred_per_frame\": "), 5.0) << out;
  EXPECT_LE(number("\"server_budget_kbps\": "), 64.0 * 1.05) << out;
  EXPECT_GT(number("\"pose_step\": {\"mean\": "), 0.0) << "the soldiers move between their records: " << out;
  ASSERT_EQ(run_command(guff + "watch --fps 30 --seconds 1 --format delta --max-kbps 32" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find("budget 32 kbit/s: "), std::string::npos) << out;
  EXPECT_NE(out.find(" deferred (*)"), std::string::npos) << out;
  EXPECT_NE(out.find("\n *"), std::string::npos) << "a deferred character keeps its row: " << out;
  ASSERT_EQ(run_command(guff + "watch --json --fps 30 --seconds 1 --max-kbps 16" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"max_kbps\": 16, \"budget_kbps\": "), std::string::npos) << out;
  // --eye gives the budget's priorities an eye (ClientReport.view); a bad one is refused.
  ASSERT_EQ(run_command(guff + "load --json --clients 1 --fps 30 --seconds 1 --format delta --max-kbps 64 --eye 0,0,0" +
                            at,
                        &out, &err),
            0)
      << err;
  EXPECT_NE(out.find("\"max_kbps\": 64"), std::string::npos) << out;
  EXPECT_EQ(run_command(guff + "load --eye 1,2" + at, &out, &err), 1);
  EXPECT_NE(err.find("--eye needs X,Y,Z"), std::string::npos) << err;
  EXPECT_EQ(run_command(guff + "load --max-kbps 8" + at, &out, &err), 1);
  EXPECT_NE(err.find("max_kbps must be 0 (no budget) or in [16, 1000000]"), std::string::npos) << err;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
