// examples/joint_at_render_time (the real binary) against the real guffd --demo: it connects,
// subscribes at 60 fps and prints one joint's world position at each of its render times. The
// test checks every line it promises: the count, that the joint is on the character (near the
// position guffd reports for it), and that the render loop mostly interpolates.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "net/net_support.h"

namespace guff::test {
namespace {

// Runs `bin args...` with stdout in a file; its exit code, or -1 when it had to be killed (the
// deadline is a hang guard only).
int run_to_file(const std::string& bin, std::vector<std::string> args, const std::string& out_file) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0) _exit(126);
    dup2(out, 1);
    args.insert(args.begin(), bin);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  const bool done = wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 120.0);
  if (!done) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Examples, JointAtRenderTimePrintsInterpolatedJointPositions) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  // The process id in the name: another checkout's suite on the same machine runs this test too,
  // and a shared /tmp file truncated under this one's reader reads back as NULs (seen once).
  const std::string out = testing::TempDir() + "/joint_at_render_time." + std::to_string(getpid()) + ".out";
  constexpr int kFrames = 120;
  const int code = run_to_file(bin_path("joint_at_render_time"),
                               {"--server", "127.0.0.1:" + std::to_string(server.port()), "--frames",
                                std::to_string(kFrames), "--hz", "60", "--joint", "head", "--delay-frames", "12"},
                               out);
  ASSERT_EQ(code, 0);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::remove(out.c_str());

  // The characters' positions now: the joint must lie on one of them (the head of a 72-unit
  // soldier is within 100 units of its model origin; the demo's soldiers walk slowly).
  guff::v1::Snapshot snap;
  ASSERT_TRUE(server.stub()->GetSnapshot(context().get(), {}, &snap).ok());

  // Line by line with sscanf (std::regex trips GCC 12's -Wmaybe-uninitialized under ASan).
  int lines = 0, interpolated = 0;
  bool summary = false;
  std::istringstream stream(text);
  for (std::string l; std::getline(stream, l);) {
    int n = 0;
    unsigned id = 0;
    double x = 0, y = 0, z = 0;
    char state[64] = {};
    unsigned long long received = 0, drops = 0;
    double fps = 0, p99 = 0;
    if (std::sscanf(l.c_str(), "received %llu frames, %lf fps, latency p99 %lf ms, server drops %llu", &received, &fps,
                    &p99, &drops) == 4) {
      summary = true;
      EXPECT_GT(received, 0u) << l;
      continue;
    }
    ASSERT_EQ(std::sscanf(l.c_str(), "frame %d id %u joint head at %lf %lf %lf (state %63[a-z_])", &n, &id, &x, &y, &z,
                          state),
              6)
        << "an unexpected line: " << l;
    EXPECT_EQ(n, lines) << "frames are numbered in order";
    ASSERT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) << l;
    EXPECT_GT(z, 10.0) << "a head is above the ground: " << l;
    bool found = false;
    for (const auto& ch : snap.characters()) {
      if (ch.id() != id) continue;
      found = true;
      EXPECT_LT(std::hypot(x - ch.position().x(), y - ch.position().y()), 100.0) << l;
    }
    EXPECT_TRUE(found) << "character " << id << " is not in the server's snapshot";
    if (l.find(" extrapolated") == std::string::npos && l.find(" held") == std::string::npos) ++interpolated;
    ++lines;
  }
  EXPECT_EQ(lines, kFrames) << text;
  // The render loop runs at 60 Hz against a 60 fps stream it trails by 12 intervals (200 ms): after
  // the first 200 ms (held before the oldest frame) the render times fall between two received
  // frames. The long delay is what makes this hold on a loaded machine: at the SDK's default of two
  // intervals a single 130 ms stall of the server or of this process (seen at load 14 on 2 cores)
  // leaves every later frame late by more than the delay until the clock estimate's 1 s window
  // lowers it, and half the run is held.
  EXPECT_GT(interpolated, kFrames / 2) << text;
  EXPECT_TRUE(summary) << text;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
