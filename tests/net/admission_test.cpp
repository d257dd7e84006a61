// Admission control end to end against the real guffd: --max-characters and --tick-budget-share
// refuse Spawn with RESOURCE_EXHAUSTED and a message that says why, the world keeps ticking, and
// GetServerInfo reports the measured cost. Asserted by counts and ticks, never by wall time.
#include <gtest/gtest.h>

#include <string>

#include "guffd_config.h"
#include "guffd_flags.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

bool contains(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

grpc::Status spawn(guff::v1::Guff::Stub& stub, uint32_t* id = nullptr, float x = 0.0f) {
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  req.mutable_position()->set_x(x);
  guff::v1::SpawnReply reply;
  grpc::Status s = stub.Spawn(context().get(), req, &reply);
  if (id != nullptr) *id = reply.id();
  return s;
}

guff::v1::ServerStats stats(guff::v1::Guff::Stub& stub) {
  guff::v1::ServerInfo info;
  EXPECT_TRUE(stub.GetServerInfo(context().get(), {}, &info).ok());
  return info.stats();
}

// Waits (a hang guard only) until the server has ticked `ticks` more times than it had.
bool ticks_pass(guff::v1::Guff::Stub& stub, uint64_t ticks) {
  const uint64_t from = stats(stub).tick();
  return wait_until([&] { return stats(stub).tick() >= from + ticks; });
}

TEST(Admission, SettingsReadFromTheFileAndTheFlags) {
  auto r = server::parse_guffd_config(R"({"max_characters": 5, "tick_budget_share": 0.5})", "guffd.json", "/etc");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->max_characters, 5);
  EXPECT_EQ(r->tick_budget_share, 0.5);
  const server::ServerOptions o = server::to_server_options(*r, {});
  EXPECT_EQ(o.max_characters, 5);
  EXPECT_EQ(o.tick_budget_share, 0.5);
  auto bad = server::parse_guffd_config(R"({"tick_budget_share": 2})", "guffd.json", "/etc");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "guffd.json:1:23: tick_budget_share: must be in [0, 1], got 2");
  bad = server::parse_guffd_config(R"({"max_characters": 0})", "guffd.json", "/etc");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "guffd.json:1:20: max_characters: must be in [1, 1048575], got 0");
  server::GuffdConfig c;
  ASSERT_TRUE(server::apply_guffd_flag(c, "max-characters", "7").ok());
  ASSERT_TRUE(server::apply_guffd_flag(c, "tick-budget-share", "0").ok());
  EXPECT_EQ(c.max_characters, 7);
  EXPECT_EQ(c.tick_budget_share, 0.0);
  EXPECT_FALSE(server::apply_guffd_flag(c, "tick-budget-share", "-0.1").ok());
  // The defaults: 20000 characters, three quarters of the tick.
  EXPECT_EQ(server::GuffdConfig{}.max_characters, 20000);
  EXPECT_EQ(server::GuffdConfig{}.tick_budget_share, 0.75);
}

TEST(Admission, MaxCharactersRefusesBeyondAndTheWorldTicksOn) {
  Guffd server({"--max-characters", "3", "--tick-budget-share", "0"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  uint32_t first = 0;
  ASSERT_TRUE(spawn(*stub, &first).ok());
  ASSERT_TRUE(spawn(*stub).ok());
  ASSERT_TRUE(spawn(*stub).ok());
  for (int i = 0; i < 3; ++i) {
    const grpc::Status s = spawn(*stub);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_EQ(s.error_message(), "the world holds its maximum of 3 characters");
  }
  ASSERT_TRUE(ticks_pass(*stub, 10));
  guff::v1::ServerStats st = stats(*stub);
  EXPECT_EQ(st.characters(), 3u);
  EXPECT_EQ(st.max_characters(), 3u);
  EXPECT_EQ(st.world_budget_ms(), 0.0);    // the cost check is off
  EXPECT_GT(st.character_cost_us(), 0.0);  // measured all the same
  // A despawn makes room for one.
  guff::v1::DespawnRequest req;
  req.set_id(first);
  guff::v1::DespawnReply reply;
  ASSERT_TRUE(stub->Despawn(context().get(), req, &reply).ok());
  EXPECT_TRUE(spawn(*stub).ok());
  EXPECT_EQ(spawn(*stub).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(server.stop(), 0);
}

// A share so small (1e-6 of a 16.7 ms tick: 17 ns) that one measured soldier fills it: the
// first spawn is admitted (nothing measured yet), every later one refused with the estimate,
// the share and the load, while the world ticks and streams on.
TEST(Admission, TickBudgetShareRefusesByTheMeasuredCost) {
  Guffd server({"--tick-budget-share", "0.000001"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  ASSERT_TRUE(spawn(*stub).ok());
  ASSERT_TRUE(wait_until([&] { return stats(*stub).character_cost_us() > 0.0; }));
  for (int i = 0; i < 3; ++i) {
    const grpc::Status s = spawn(*stub, nullptr, 300.0f * float(i + 1));
    ASSERT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    const std::string& m = s.error_message();
    EXPECT_TRUE(contains(m, "admission: one more 'soldier' would take the world to about ")) << m;
    EXPECT_TRUE(contains(m, "over its share 1e-06 of the 16.67 ms tick (0.000 ms)")) << m;
    EXPECT_TRUE(contains(m, " us per 'soldier' per tick; 1 characters now need about ")) << m;
    EXPECT_TRUE(contains(m, "raise --tick-budget-share or lower --tick-rate")) << m;
  }
  // The world ticks on with its one character, and a stream gets frames tick after tick.
  const uint64_t before = stats(*stub).tick();
  auto ctx = context(20);
  auto stream = stub->Stream(ctx.get());
  guff::v1::ClientReport report;
  report.set_fps(60);
  ASSERT_TRUE(stream->Write(report));
  uint64_t last = 0;
  for (int i = 0; i < 30; ++i) {
    guff::v1::Frame f;
    ASSERT_TRUE(stream->Read(&f)) << i;
    EXPECT_GT(f.tick(), last);
    EXPECT_GE(f.tick(), before);
    EXPECT_EQ(f.characters_size(), 1);
    last = f.tick();
  }
  ctx->TryCancel();
  const guff::v1::ServerStats st = stats(*stub);
  EXPECT_EQ(st.characters(), 1u);
  EXPECT_GE(st.tick(), before + 30);
  EXPECT_GT(st.character_cost_us(), 0.0);
  EXPECT_NEAR(st.predicted_world_ms(), st.character_cost_us() * 1e-3, 1e-9);
  EXPECT_NEAR(st.world_budget_ms(), 1e-6 * 1000.0 / 60.0, 1e-12);
  EXPECT_EQ(st.max_characters(), 20000u);
  EXPECT_EQ(server.stop(), 0);
}

// The default share admits an ordinary world: 10 soldiers at 10 Hz (the share is 75 ms; even a
// first tick the loaded machine preempts for tens of milliseconds keeps the estimate well below
// it), and the figures GetServerInfo gives for them.
TEST(Admission, DefaultShareAdmitsAnOrdinaryWorld) {
  Guffd server({"--tick-rate", "10"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(spawn(*stub, nullptr, 150.0f * float(i)).ok()) << i;
    if (i == 0) {
      ASSERT_TRUE(ticks_pass(*stub, 2));  // measured from here on
    }
  }
  ASSERT_TRUE(ticks_pass(*stub, 3));
  const guff::v1::ServerStats st = stats(*stub);
  EXPECT_EQ(st.characters(), 10u);
  EXPECT_NEAR(st.world_budget_ms(), 0.75 * 1000.0 / 10.0, 1e-9);
  EXPECT_GT(st.character_cost_us(), 0.0);
  EXPECT_GT(st.predicted_world_ms(), 0.0);
  EXPECT_LT(st.predicted_world_ms(), st.world_budget_ms());
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
