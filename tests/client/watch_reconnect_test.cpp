// `guff watch --reconnect` (the real guff and guffd binaries): a watch outlives a server restart on
// the same port; without the flag the stream's end ends the watch with its status.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "net/net_support.h"

namespace guff::test {
namespace {

// `guff ARGS...` as a child with stdout and stderr in files; its pid.
pid_t start_guff(const std::vector<std::string>& args, const std::string& out_file, const std::string& err_file) {
  const std::string bin = bin_path("guff");
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0 || err < 0) _exit(126);
    dup2(out, 1);
    dup2(err, 2);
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

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The child's wait status, or -1 (and the child killed) when it has not exited within the hang guard.
int wait_exit(pid_t pid) {
  int status = 0;
  if (wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; })) return status;
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

TEST(WatchReconnect, AWatchOutlivesAServerRestartOnTheSamePort) {
  auto first = std::make_unique<Guffd>(std::vector<std::string>{"--demo"});
  const int port = first->port();
  ASSERT_GT(port, 0);
  const std::string dir = temp_dir("watch");
  const std::string out = dir + "/watch.jsonl", err = dir + "/watch.err";
  const pid_t watcher =
      start_guff({"watch", "--json", "--fps", "30", "--reconnect", "--server", first->address()}, out, err);
  ASSERT_GT(watcher, 0);
  ASSERT_TRUE(wait_until([&] { return lines(text_of(out)) >= 5; })) << text_of(err);
  EXPECT_EQ(text_of(out).find("\"id\": 13"), std::string::npos);  // the first server has the demo's 12
  EXPECT_EQ(first->stop(SIGKILL), 128 + SIGKILL);
  first.reset();
  Guffd second({"--demo", "--listen", "127.0.0.1:" + std::to_string(port)});
  ASSERT_EQ(second.port(), port);
  std::string o, e;
  ASSERT_EQ(run_command(bin_path("guff") + " spawn --server " + second.address(), &o, &e), 0) << e;
  ASSERT_EQ(o, "13\n");
  // Frames with the second server's own character: the watch reconnected by itself.
  EXPECT_TRUE(wait_until([&] { return text_of(out).find("\"id\": 13") != std::string::npos; }))
      << text_of(err) << text_of(out);
  EXPECT_NE(text_of(err).find("guff watch: the stream ended (14: "), std::string::npos) << text_of(err);
  EXPECT_NE(text_of(err).find("; reconnecting"), std::string::npos) << text_of(err);
  kill(watcher, SIGTERM);
  int status = wait_exit(watcher);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;

  // Without --reconnect the server's end is the watch's: exit 1 with the status.
  const pid_t plain = start_guff({"watch", "--json", "--server", second.address()}, out, err);
  ASSERT_GT(plain, 0);
  ASSERT_TRUE(wait_until([&] { return lines(text_of(out)) >= 2; })) << text_of(err);
  EXPECT_EQ(second.stop(SIGKILL), 128 + SIGKILL);
  status = wait_exit(plain);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  EXPECT_NE(text_of(err).find("guff watch: unavailable (14): "), std::string::npos) << text_of(err);
}

}  // namespace
}  // namespace guff::test
