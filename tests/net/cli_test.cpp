// End-to-end with the real guff client binary against the real guffd.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "net/net_support.h"

namespace guff::test {
namespace {

// `guff ARGS...` as a child process with its stdout in `out_file`; its pid.
pid_t start_guff(const std::vector<std::string>& args, const std::string& out_file) {
  const std::string bin = bin_path("guff");
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (fd < 0 || devnull < 0) _exit(126);
    dup2(fd, 1);
    dup2(devnull, 2);
    std::vector<std::string> all = {bin};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// The frame marks of `guff watch --json` output: one line per frame, "tick" and "drops" in each.
std::vector<FrameMark> watch_marks(const std::string& out) {
  std::vector<FrameMark> marks;
  size_t at = 0;
  while (at < out.size()) {
    size_t eol = out.find('\n', at);
    if (eol == std::string::npos) break;  // a line still being written
    const std::string line = out.substr(at, eol - at);
    at = eol + 1;
    const auto tick = line.find("\"tick\": "), drops = line.find("\"drops\": ");
    if (tick == std::string::npos || drops == std::string::npos) {
      ADD_FAILURE() << "not a frame line: " << line;
      continue;
    }
    marks.push_back({std::stoull(line.substr(tick + 8)), std::stoull(line.substr(drops + 9))});
  }
  return marks;
}

TEST(E2eCli, SpawnEventWatchSnapshotLoad) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const std::string guff = bin_path("guff") + " ";
  const std::string at = " --server " + server.address();
  std::string out, err;
  ASSERT_EQ(run_command(guff + "spawn --json --x 5" + at, &out, &err), 0) << err;
  ASSERT_EQ(out, "{\"id\": 13}\n");  // after the demo's dozen
  // A watch that is already running sees the event take effect: started first, the event sent once
  // it prints frames, stopped once a frame shows the attack (or after the 60 s hang guard).
  const std::string watched = temp_dir("cli") + "/watch.jsonl";
  const pid_t watcher =
      start_guff({"watch", "--json", "--fps", "30", "--ids", "13", "--server", server.address()}, watched);
  ASSERT_GT(watcher, 0);
  const auto watched_text = [&] {
    std::ifstream in(watched, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  EXPECT_TRUE(wait_until([&] { return watch_marks(watched_text()).size() >= 5; })) << watched_text();
  ASSERT_EQ(run_command(guff + "event 13 --state attack" + at, &out, &err), 0) << err;
  EXPECT_TRUE(wait_until([&] {
    const std::string text = watched_text();
    return text.find("\"state\": \"attack\"") != std::string::npos && watch_marks(text).size() >= 20;
  })) << "no attacking frame in 60 s:\n"
      << watched_text();
  kill(watcher, SIGTERM);  // watch has no bound here: it runs until it is stopped
  int status = 0;
  ASSERT_EQ(waitpid(watcher, &status, 0), watcher);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  out = watched_text();
  EXPECT_NE(out.find("\"state\": \"attack\""), std::string::npos) << out;
  // One line per frame of the 30 fps stream: every second server tick.
  EXPECT_TRUE(on_frame_grid(watch_marks(out), 2)) << out;
  EXPECT_NE(run_command(guff + "event 999 --state attack" + at, &out, &err), 0);
  EXPECT_NE(err.find("no character 999"), std::string::npos) << err;
  // --seconds ends the watch by itself (exit 0) after at least one frame, all on the grid.
  ASSERT_EQ(run_command(guff + "watch --json --fps 30 --seconds 1 --ids 13" + at, &out, &err), 0) << err;
  const std::vector<FrameMark> marks = watch_marks(out);
  ASSERT_GE(marks.size(), 1u) << out;
  EXPECT_EQ(marks.front().drops, 0u);
  if (marks.size() >= 2) {
    EXPECT_TRUE(on_frame_grid(marks, 2)) << out;
  }
  EXPECT_NE(out.find("\"id\": 13"), std::string::npos) << out;
  // The live view shows a --note under its header (tools/demo.sh: the viewer's URL).
  ASSERT_EQ(run_command(guff + "watch --fps 30 --seconds 1 --note 'viewer: http://x/'" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find(" drops "), std::string::npos) << out;
  EXPECT_NE(out.find("\nviewer: http://x/\n\n"), std::string::npos) << out;
  ASSERT_EQ(run_command(guff + "snapshot --json" + at, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"id\": 13"), std::string::npos);
  ASSERT_EQ(run_command(guff + "load --json --clients 2 --characters 4 --fps 30 --seconds 1" + at, &out, &err), 0)
      << err;
  // (Whether a client of a loaded machine drops a frame is timing, not behaviour: the drop
  // accounting itself is asserted by ServerFaults.StalledReader... on the tick grid.)
  for (const char* key :
       {"\"frames_per_second\"", "\"drops\": ", "\"errors\": 0", "\"bytes_per_second\"", "\"p99\"", "\"max\""})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  // --watch K: each client watches K of the server's characters; the summary says what arrived.
  ASSERT_EQ(run_command(guff + "load --json --clients 3 --watch 4 --fps 30 --seconds 1 --timeout 5" + at, &out, &err),
            0)
      << err;
  for (const char* key : {"\"watch\": 4", "\"errors\": 0", "\"bytes_per_character_frame\"", "\"client_fps\"",
                          "\"server\": {\"characters\": 13"})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  const auto fps_at = out.find("\"min\": ");
  ASSERT_NE(fps_at, std::string::npos);
  // Every client received frames in the measured window (the rate itself is a wall-clock figure).
  EXPECT_GT(std::stod(out.substr(fps_at + 7)), 0.0) << out;
  // --timeout is checked, not ignored.
  EXPECT_EQ(run_command(guff + "snapshot --timeout soon" + at, &out, &err), 1);
  EXPECT_NE(err.find("--timeout needs seconds"), std::string::npos) << err;
  EXPECT_EQ(run_command(guff + "snapshot --timeout 0" + at, &out, &err), 1);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
