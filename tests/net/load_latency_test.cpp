// `guff load --event-latency` end to end against the real guffd at a small scale: the summary
// reports command -> frame latencies for every kind of command, and the probe saw its effects.
// The values are timing and are not asserted; that they were measured is.
#include <gtest/gtest.h>

#include <string>

#include "guff/base/json_reader.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

double number_at(const JsonValue& object, const char* key) {
  const JsonMember* m = object.find(key);
  EXPECT_NE(m, nullptr) << key;
  return m == nullptr ? -1.0 : m->value.number;
}

TEST(LoadEventLatency, ReportsCommandToFrameLatencyOfEveryKind) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  const std::string guff = bin_path("guff") + " ";
  std::string out, err;
  ASSERT_EQ(run_command(guff + "load --json --event-latency --clients 2 --characters 4 --fps 30 --seconds 2 --server " +
                            server.address(),
                        &out, &err),
            0)
      << err << out;
  auto doc = read_json(out, "guff load");
  ASSERT_TRUE(doc.ok()) << doc.error().to_string() << "\n" << out;
  const JsonMember* e = doc->find("event_latency_ms");
  ASSERT_NE(e, nullptr) << out;
  const double samples = number_at(e->value, "samples");
  EXPECT_GT(samples, 0.0) << out;
  EXPECT_GT(number_at(e->value, "p50"), 0.0) << out;
  EXPECT_GE(number_at(e->value, "p99"), number_at(e->value, "p50")) << out;
  EXPECT_GE(number_at(e->value, "max"), number_at(e->value, "p99")) << out;
  double kinds = 0.0;
  for (const char* kind : {"spawn", "event", "damage", "state"}) {
    const JsonMember* k = e->value.find(kind);
    ASSERT_NE(k, nullptr) << kind << " in " << out;
    EXPECT_GE(number_at(k->value, "samples"), 1.0) << kind << " in " << out;  // the effect was seen
    EXPECT_GT(number_at(k->value, "p50"), 0.0) << kind << " in " << out;
    kinds += number_at(k->value, "samples");
  }
  EXPECT_EQ(kinds, samples);
  // The load itself ran as usual, and its probe's character is gone with the load's.
  EXPECT_EQ(number_at(*doc, "errors"), 0.0) << out;
  // ServerStats are written once per tick: the count is read two ticks after the load ended (right
  // after it, the tick that applies the last despawns may not have run yet; seen at idle).
  auto stub = server.stub();
  guff::v1::ServerInfo info;
  ASSERT_TRUE(stub->GetServerInfo(context().get(), {}, &info).ok());
  const uint64_t ended = info.stats().tick();
  ASSERT_TRUE(wait_until(
      [&] { return stub->GetServerInfo(context().get(), {}, &info).ok() && info.stats().tick() >= ended + 2; }));
  EXPECT_EQ(info.stats().characters(), 0u);
  // Without the flag the summary has no such object (the output is as before).
  ASSERT_EQ(run_command(guff + "load --json --clients 1 --characters 1 --fps 30 --seconds 1 --server " +
                            server.address(),
                        &out, &err),
            0)
      << err;
  EXPECT_EQ(out.find("event_latency_ms"), std::string::npos) << out;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
