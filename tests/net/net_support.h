#pragma once
// Helpers for the end-to-end tests: the real guffd binary on a free loopback port, real gRPC
// stubs with a deadline on every call. Header-only (tests/CMakeLists.txt globs *_test.cpp).

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "guff/v1/guff.grpc.pb.h"
#include "support/test_support.h"

namespace guff::test {

// A guffd child process. The destructor kills it (SIGKILL) if a test did not stop it.
class Guffd {
 public:
  explicit Guffd(std::vector<std::string> args) {
    int out[2];
    if (pipe(out) != 0) return;
    const std::string bin = bin_path("guffd");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      close(out[0]);
      close(out[1]);
      std::vector<std::string> all = {bin, "--listen", "127.0.0.1:0"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (std::string& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    out_fd_ = out[0];
    // "listening on HOST:PORT"; the deadline only guards against a hang (ASan builds on a loaded
    // machine start slowly): a server that never listens leaves port() 0 and the test fails on it.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (port_ == 0 && std::chrono::steady_clock::now() < deadline) {
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char buf[256];
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n <= 0) break;
      stdout_.append(buf, static_cast<size_t>(n));
      const auto at = stdout_.find("listening on ");
      const auto eol = stdout_.find('\n', at == std::string::npos ? 0 : at);
      if (at != std::string::npos && eol != std::string::npos) {
        const std::string addr = stdout_.substr(at + 13, eol - at - 13);
        port_ = std::stoi(addr.substr(addr.rfind(':') + 1));
        // guffd prints "viewer at http://HOST:PORT/" before it, when it serves the viewer.
        const auto viewer = stdout_.find("viewer at ");
        if (viewer != std::string::npos && viewer < at) {
          viewer_url_ = stdout_.substr(viewer + 10, stdout_.find('\n', viewer) - viewer - 10);
          const auto colon = viewer_url_.rfind(':');
          http_port_ = std::stoi(viewer_url_.substr(colon + 1));
        }
      }
    }
  }
  ~Guffd() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
  }
  Guffd(const Guffd&) = delete;
  Guffd& operator=(const Guffd&) = delete;

  int port() const { return port_; }
  // The viewer's port and URL ("http://HOST:PORT/"), when guffd serves it (0 and "" otherwise).
  int http_port() const { return http_port_; }
  const std::string& viewer_url() const { return viewer_url_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

  // Sends `sig` and waits up to `seconds` for the exit; the exit status, or -1 on timeout.
  int stop(int sig = SIGTERM, double seconds = 10.0) {
    kill(pid_, sig);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

  // Resident memory of the server in KiB (from /proc), for the bounded-memory tests.
  long rss_kib() const {
    const std::string s = read_proc("/proc/" + std::to_string(pid_) + "/status");
    const auto at = s.find("VmRSS:");
    return at == std::string::npos ? -1 : std::stol(s.substr(at + 6));
  }

  std::unique_ptr<guff::v1::Guff::Stub> stub() const {
    return guff::v1::Guff::NewStub(grpc::CreateChannel(address(), grpc::InsecureChannelCredentials()));
  }

 private:
  static std::string read_proc(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "r");
    if (!f) return {};
    std::string s;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    std::fclose(f);
    return s;
  }

  pid_t pid_ = -1;
  int out_fd_ = -1;
  int port_ = 0;
  int http_port_ = 0;
  std::string viewer_url_;
  bool exited_ = false;
  std::string stdout_;
};

// A client context with a deadline and, when given, the bearer token.
inline std::unique_ptr<grpc::ClientContext> context(double seconds = 5.0, const std::string& token = "") {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(seconds)));
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  return ctx;
}

// Polls `done` every 10 ms until it holds or `seconds` pass (a hang guard, never the thing a test
// asserts); whether it held.
template <class Pred>
bool wait_until(Pred done, double seconds = 60.0) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// What a stream's frame says about its place in the stream: the server tick it was sampled
// after and the frames the stream had lost to a slow reader when it was sent.
struct FrameMark {
  uint64_t tick = 0;
  uint64_t drops = 0;
};

// Checks the frames one stream received against the server's frame grid, exactly. A stream at
// `step` ticks per frame (tick rate / fps, an integer here) gets its first frame on the first tick
// after its report and then one on every tick that is a multiple of `step`, each sampled after
// that tick. A frame is lost only when a newer one replaces it while it waits for a slow reader;
// the lost frames show as gaps of whole grid steps. A queue drops only its oldest pending frame,
// so when a frame is sent every older frame not sent has been dropped and no newer one has: its
// drops (the count as it is sent) are exactly the frames lost before it. So the ticks alone say
// which frames were lost, and the drops field must agree with them frame by frame.
// `lost` (when given) receives the number of frames lost between the first and the last.
inline ::testing::AssertionResult on_frame_grid(const std::vector<FrameMark>& got, uint64_t step,
                                                uint64_t* lost = nullptr) {
  if (got.size() < 2) return ::testing::AssertionFailure() << "only " << got.size() << " frames";
  if (got[0].drops != 0) return ::testing::AssertionFailure() << "the first frame reports " << got[0].drops << " drops";
  const uint64_t first_grid = (got[0].tick / step + 1) * step;  // the first grid tick after the first frame
  uint64_t prev_index = 0;
  for (size_t k = 1; k < got.size(); ++k) {
    const FrameMark& f = got[k];
    if (f.tick < first_grid || f.tick % step != 0)
      return ::testing::AssertionFailure() << "frame " << k << " at tick " << f.tick << " is off the " << step
                                           << "-tick grid (the first frame was at tick " << got[0].tick << ")";
    const uint64_t index = 1 + (f.tick - first_grid) / step;  // which frame the server offered
    if (index <= prev_index)
      return ::testing::AssertionFailure() << "frame " << k << " at tick " << f.tick << " does not advance";
    const uint64_t lost_before = index - k;
    if (f.drops != lost_before)
      return ::testing::AssertionFailure() << "frame " << k << " at tick " << f.tick << " reports " << f.drops
                                           << " drops; the ticks say " << lost_before << " frames were lost before it";
    prev_index = index;
  }
  if (lost) *lost = prev_index + 1 - got.size();
  return ::testing::AssertionSuccess();
}

inline guff::v1::ClientReport report(double fps, guff::v1::PoseFormat format = guff::v1::POSE_NONE) {
  guff::v1::ClientReport r;
  r.set_fps(fps);
  r.set_format(format);
  return r;
}

}  // namespace guff::test
