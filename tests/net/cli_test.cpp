// End-to-end with the real guff client binary against the real guffd.
#include <string>

#include "net/net_support.h"

namespace guff::test {
namespace {

TEST(E2eCli, SpawnEventWatchSnapshotLoad) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const std::string guff = bin_path("guff") + " ";
  const std::string at = " --server " + server.address();
  std::string out, err;
  ASSERT_EQ(run_command(guff + "spawn --json --x 5" + at, &out, &err), 0) << err;
  ASSERT_EQ(out, "{\"id\": 13}\n");  // after the demo's dozen
  ASSERT_EQ(run_command(guff + "event 13 --state attack" + at, &out, &err), 0) << err;
  EXPECT_NE(run_command(guff + "event 999 --state attack" + at, &out, &err), 0);
  EXPECT_NE(err.find("no character 999"), std::string::npos) << err;
  ASSERT_EQ(run_command(guff + "watch --json --fps 30 --seconds 1 --ids 13" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"state\": \"attack\""), std::string::npos);
  int lines = 0;
  for (char ch : out) lines += ch == '\n';
  EXPECT_GE(lines, 20);
  EXPECT_LE(lines, 40);
  ASSERT_EQ(run_command(guff + "snapshot --json" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"id\": 13"), std::string::npos);
  ASSERT_EQ(run_command(guff + "load --json --clients 2 --characters 4 --fps 30 --seconds 1" + at, &out, &err), 0) << err;
  for (const char* key : {"\"frames_per_second\"", "\"drops\": 0", "\"errors\": 0", "\"bytes_per_second\"", "\"p99\"", "\"max\""})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  // --watch K: each client watches K of the server's characters; the summary says what arrived.
  ASSERT_EQ(run_command(guff + "load --json --clients 3 --watch 4 --fps 30 --seconds 1 --timeout 5" + at, &out, &err), 0)
      << err;
  for (const char* key : {"\"watch\": 4", "\"errors\": 0", "\"bytes_per_character_frame\"", "\"client_fps\"",
                          "\"server\": {\"characters\": 13"})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  const auto fps_at = out.find("\"min\": ");
  ASSERT_NE(fps_at, std::string::npos);
  EXPECT_GT(std::stod(out.substr(fps_at + 7)), 15.0) << out;  // every client received frames
  // --timeout is checked, not ignored.
  EXPECT_EQ(run_command(guff + "snapshot --timeout soon" + at, &out, &err), 1);
  EXPECT_NE(err.find("--timeout needs seconds"), std::string::npos) << err;
  EXPECT_EQ(run_command(guff + "snapshot --timeout 0" + at, &out, &err), 1);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
