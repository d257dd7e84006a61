// Crash-safe snapshots against the real guffd (issue 13 (1): a crash while writing --snapshot-out
// truncated the previous snapshot in place). guffd is killed with SIGKILL at many points of the
// write — by bytes, deterministically: the GUFF_TEST_KILL_WRITE_AT hook of guff/base/atomic_file.h
// makes the process kill itself after N bytes of the new file, after its fsync, or after the
// rename — and each time the snapshot file must load, checksums and all: the previous snapshot
// when the kill came before the rename, the complete new one after it.
#include <signal.h>
#include <stdlib.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "guff/world/world.h"
#include "net/net_support.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

namespace fs = std::filesystem;

std::vector<uint8_t> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Whether `path` loads into a World with the soldier (its checksums verified); the message if not.
std::string load_error(const std::string& path) {
  world::World w;
  if (!w.add_type(soldier_type()).ok()) return "no soldier type";
  const auto r = w.load_snapshot(path);
  return r.ok() ? std::string() : r.error().to_string();
}

size_t temporaries(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}

// A guffd started with GUFF_TEST_KILL_WRITE_AT=point in its environment (set in this process
// only while it forks).
std::unique_ptr<Guffd> guffd_killing_at(const std::string& point, std::vector<std::string> args) {
  setenv("GUFF_TEST_KILL_WRITE_AT", point.c_str(), 1);
  auto server = std::make_unique<Guffd>(std::move(args));
  unsetenv("GUFF_TEST_KILL_WRITE_AT");
  return server;
}

// The good snapshot every kill starts from: a world of 20 soldiers, written by the World that
// guffd runs (made in process: each kill point is its own test, and a guffd per point is enough).
std::vector<uint8_t> good_snapshot(const std::string& dir) {
  const std::string path = dir + "/good.snap";
  world::World w;
  EXPECT_TRUE(w.add_type(soldier_type()).ok());
  for (int i = 0; i < 20; ++i) {
    world::SpawnParams p;
    p.position = Vec3(static_cast<float>(i) * 150.0f, 0.0f, 0.0f);
    p.state = i % 2 == 0 ? "patrol" : "idle";
    EXPECT_TRUE(w.spawn("soldier", p).ok());
  }
  for (int t = 0; t < 30; ++t) w.tick(1.0 / 60.0);
  EXPECT_TRUE(w.save_snapshot(path).ok());
  EXPECT_EQ(load_error(path), "");
  return bytes_of(path);
}

// Kill points: 50 byte counts spread over the whole new file (0 and its full size included:
// nothing written yet, everything written but not synced), the first bytes one by one, then after
// the fsync and after the rename. A byte count is a fraction k/49 of the file, which the test
// turns into bytes once it knows the file's size.
std::vector<std::string> kill_points() {
  std::vector<std::string> points;
  for (int k = 0; k < 50; ++k) points.push_back("of49:" + std::to_string(k));
  for (int n : {1, 7, 12, 16, 31, 32}) points.push_back(std::to_string(n));
  points.push_back("synced");
  points.push_back("renamed");
  return points;
}

// One test per kill point (58 in all, run in parallel by ctest), each with a guffd of its own.
class SnapshotKillPoint : public ::testing::TestWithParam<std::string> {};

TEST_P(SnapshotKillPoint, SigkillInTheWriteLeavesALoadableSnapshot) {
  const std::string dir = temp_dir("snapshot-kill");
  const std::vector<uint8_t> good = good_snapshot(dir);
  ASSERT_GT(good.size(), 100000u);
  std::string point = GetParam();
  if (point.rfind("of49:", 0) == 0) point = std::to_string(std::stoul(point.substr(5)) * good.size() / 49);
  const std::string snap = dir + "/world.snap";
  write_bytes(snap, good);
  // The server loads the good snapshot, gets one more soldier and writes the world back at SIGTERM.
  auto server = guffd_killing_at(point, {"--snapshot-in", snap, "--snapshot-out", snap});
  ASSERT_GT(server->port(), 0) << point;
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  guff::v1::SpawnReply reply;
  ASSERT_TRUE(server->stub()->Spawn(context().get(), req, &reply).ok());
  const int status = server->stop(SIGTERM, 60.0);
  ASSERT_EQ(status, 128 + SIGKILL) << "kill point " << point << ": guffd did not die in the write";
  const std::string error = load_error(snap);
  ASSERT_EQ(error, "") << "kill point " << point;
  const std::vector<uint8_t> now = bytes_of(snap);
  if (point == "renamed") {
    EXPECT_NE(now, good) << "after the rename the file is the new snapshot";
    EXPECT_EQ(temporaries(dir), 0u);
  } else {
    EXPECT_EQ(now, good) << "kill point " << point << ": before the rename the old snapshot is untouched";
    EXPECT_EQ(temporaries(dir), 1u) << "the cut temporary is beside it, not in its place";
  }
}

INSTANTIATE_TEST_SUITE_P(SnapshotKill, SnapshotKillPoint, ::testing::ValuesIn(kill_points()),
                         [](const ::testing::TestParamInfo<std::string>& point_info) {
                           std::string name;
                           for (char c : point_info.param)
                             name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

// --snapshot-every writes while serving (off the tick thread), and a kill in one of those writes
// leaves the last good snapshot too.
TEST(SnapshotKill, PeriodicSnapshotsAreWrittenAndSurviveAKill) {
  const std::string dir = temp_dir("snapshot-every");
  const std::string snap = dir + "/world.snap";
  {
    Guffd server({"--demo", "--demo-soldiers", "4", "--snapshot-out", snap, "--snapshot-every", "0.2"});
    ASSERT_GT(server.port(), 0);
    ASSERT_TRUE(wait_until([&] { return fs::exists(snap); }));
    EXPECT_EQ(load_error(snap), "");
    world::World w;
    ASSERT_TRUE(w.add_type(soldier_type()).ok());
    ASSERT_TRUE(w.load_snapshot(snap).ok());
    EXPECT_EQ(w.num_characters(), 4u);
    EXPECT_EQ(server.stop(), 0);
  }
  const std::vector<uint8_t> good = bytes_of(snap);
  for (const std::string point : {"0", "5000", "synced"}) {
    write_bytes(snap, good);
    auto server = guffd_killing_at(point, {"--snapshot-in", snap, "--snapshot-out", snap, "--snapshot-every", "0.2"});
    ASSERT_GT(server->port(), 0);
    // No signal: the first periodic write kills it.
    EXPECT_EQ(server->stop(0, 60.0), 128 + SIGKILL) << point;
    EXPECT_EQ(load_error(snap), "") << point;
    EXPECT_EQ(bytes_of(snap), good) << point;
  }
}

TEST(SnapshotKill, SnapshotEveryNeedsSnapshotOut) {
  std::string out, err;
  EXPECT_EQ(run_command(bin_path("guffd") + " --listen 127.0.0.1:0 --snapshot-every 5", &out, &err), 1);
  EXPECT_NE(err.find("snapshot_every (--snapshot-every) needs snapshot_out (--snapshot-out)"), std::string::npos)
      << err;
  EXPECT_EQ(run_command(bin_path("guffd") + " --listen 127.0.0.1:0 --snapshot-every -1", &out, &err), 1);
  EXPECT_NE(err.find("--snapshot-every: must be in [0, 86400], got -1"), std::string::npos) << err;
}

}  // namespace
}  // namespace guff::test
