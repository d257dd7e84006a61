// guffd's log: the rate limiter on an injected clock, the Log's lines, and end to end that a
// client flooding a real guffd with bad calls cannot grow its stderr without bound.
#include "log.h"

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "guff/v1/guff.grpc.pb.h"
#include "guff_server.h"
#include "support/test_support.h"

namespace guff::test {
namespace {

using server::Log;
using server::LogCategory;
using server::RateLimiter;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

size_t count_containing(const std::vector<std::string>& lines, const std::string& what) {
  size_t n = 0;
  for (const std::string& l : lines) n += l.find(what) != std::string::npos;
  return n;
}

// The sum of N over "suppressed N similar messages (<category>)" lines.
uint64_t suppressed_in(const std::vector<std::string>& lines, const std::string& category) {
  static const std::regex re("suppressed ([0-9]+) similar messages \\((.*)\\)$");
  uint64_t n = 0;
  for (const std::string& l : lines) {
    std::smatch m;
    if (std::regex_search(l, m, re) && m[2] == category) n += std::stoull(m[1]);
  }
  return n;
}

TEST(RateLimiter, ABurstThenOnePerSecondPerCategory) {
  double now = 100.0;
  RateLimiter limiter(2, {20.0, 1.0}, [&] { return now; });
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(limiter.admit(0)) << i;
  for (int i = 0; i < 480; ++i) EXPECT_FALSE(limiter.admit(0)) << i;
  EXPECT_TRUE(limiter.admit(1));  // another category has a bucket of its own
  EXPECT_EQ(limiter.take_suppressed(0), 480u);
  EXPECT_EQ(limiter.take_suppressed(0), 0u);  // taken
  EXPECT_EQ(limiter.take_suppressed(1), 0u);
  now += 0.5;  // half a token
  EXPECT_FALSE(limiter.admit(0));
  now += 0.5;  // one
  EXPECT_TRUE(limiter.admit(0));
  EXPECT_FALSE(limiter.admit(0));
  now += 3.0;  // three
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(limiter.admit(0)) << i;
  EXPECT_FALSE(limiter.admit(0));
  now += 1000.0;  // refills up to the burst, no further
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(limiter.admit(0)) << i;
  EXPECT_FALSE(limiter.admit(0));
  EXPECT_EQ(limiter.take_suppressed(0), 4u);
  now -= 50.0;  // a clock that steps back refills nothing (and breaks nothing)
  EXPECT_FALSE(limiter.admit(0));
}

TEST(Log, LinesAreLevelledTimestampedAndLimited) {
  double now = 0.0;
  std::ostringstream out;
  Log log(spdlog::level::info, std::make_shared<spdlog::sinks::ostream_sink_mt>(out), {3.0, 1.0}, [&] { return now; });
  for (int i = 0; i < 10; ++i)
    log.write(LogCategory::kRejected, spdlog::level::warn, "rejected {} from {}: {}", "Spawn", "peer", i);
  log.write(LogCategory::kStreamStart, spdlog::level::debug, "below the level: neither written nor counted");
  for (int i = 0; i < 5; ++i) log.write(LogCategory::kServer, spdlog::level::info, "server line {}", i);  // not limited
  log.report_suppressed();
  log.report_suppressed();  // nothing new: no line
  const auto lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 3u + 5u + 1u) << out.str();
  const std::regex stamp("^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\\.[0-9]{3} (warning|info) guffd: ");
  for (const std::string& l : lines) EXPECT_TRUE(std::regex_search(l, stamp)) << l;
  EXPECT_NE(lines[0].find("warning guffd: rejected Spawn from peer: 0"), std::string::npos) << lines[0];
  EXPECT_EQ(count_containing(lines, "rejected Spawn"), 3u);
  EXPECT_EQ(count_containing(lines, "below the level"), 0u);
  // The report carries the suppressed messages' level.
  EXPECT_NE(lines.back().find("warning guffd: suppressed 7 similar messages (rejected call)"), std::string::npos)
      << lines.back();
  now += 1.0;
  log.write(LogCategory::kRejected, spdlog::level::warn, "one more after a second");
  EXPECT_EQ(count_containing(lines_of(out.str()), "one more after a second"), 1u);
}

TEST(Log, LevelsAndPrintable) {
  for (const char* name : {"trace", "debug", "info", "warn", "error", "off"})
    EXPECT_TRUE(server::parse_log_level(name).ok()) << name;
  EXPECT_EQ(*server::parse_log_level("warn"), spdlog::level::warn);
  auto bad = server::parse_log_level("loud");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("trace, debug, info, warn, error or off"), std::string::npos);
  EXPECT_EQ(server::printable("a\nb\x01"), "a\\x0ab\\x01");
  EXPECT_EQ(server::printable(std::string(300, 'x'), 10), std::string(10, 'x') + "...");
}

TEST(Log, AServerWithAnUnknownLevelDoesNotStart) {
  server::ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.log_level = "loud";
  server::GuffServer s(o);
  auto started = s.start();
  ASSERT_FALSE(started.ok());
  EXPECT_EQ(started.error().message, "--log-level must be trace, debug, info, warn, error or off, got 'loud'");
}

// A guffd child whose stderr goes to a file (tests/net's harness keeps only stdout).
class LoggedGuffd {
 public:
  LoggedGuffd(const std::string& dir, std::vector<std::string> args) : err_path_(dir + "/guffd.stderr") {
    int out[2];
    if (pipe(out) != 0) return;
    const std::string bin = bin_path("guffd");
    const int err = open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      dup2(err, 2);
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
    close(err);
    close(out[1]);
    out_fd_ = out[0];
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (port_ == 0 && std::chrono::steady_clock::now() < deadline) {
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char buf[256];
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, static_cast<size_t>(n));
      const auto at = text.find("listening on ");
      const auto eol = text.find('\n', at == std::string::npos ? 0 : at);
      if (at != std::string::npos && eol != std::string::npos)
        port_ = std::stoi(text.substr(text.rfind(':', eol) + 1, eol));
    }
  }
  ~LoggedGuffd() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
  }
  LoggedGuffd(const LoggedGuffd&) = delete;
  LoggedGuffd& operator=(const LoggedGuffd&) = delete;

  int port() const { return port_; }
  std::unique_ptr<guff::v1::Guff::Stub> stub() const {
    return guff::v1::Guff::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port_), grpc::InsecureChannelCredentials()));
  }
  // SIGTERM and the exit status (-1 when it did not exit within 10 s).
  int stop() {
    kill(pid_, SIGTERM);
    for (int i = 0; i < 500; ++i) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      usleep(20000);
    }
    return -1;
  }
  std::string stderr_text() const { return read_file(err_path_); }

 private:
  std::string err_path_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int port_ = 0;
  bool exited_ = false;
};

std::unique_ptr<grpc::ClientContext> context(const std::string& token = "") {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  return ctx;
}

TEST(GuffdLog, FiveHundredBadSpawnsLogABoundedNumberOfLines) {
  const auto started = std::chrono::steady_clock::now();
  LoggedGuffd server(temp_dir("guffd-log-flood"), {});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  for (int i = 0; i < 500; ++i) {
    guff::v1::SpawnRequest req;  // no type: INVALID_ARGUMENT
    guff::v1::SpawnReply reply;
    auto ctx = context();
    ASSERT_EQ(stub->Spawn(ctx.get(), req, &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT) << i;
  }
  // One stream start and end, with its status.
  {
    auto ctx = context();
    auto stream = stub->Stream(ctx.get());
    guff::v1::ClientReport r;
    r.set_fps(30);
    ASSERT_TRUE(stream->Write(r));
    guff::v1::Frame f;
    ASSERT_TRUE(stream->Read(&f));
    stream->WritesDone();
    while (stream->Read(&f)) {
    }
    EXPECT_TRUE(stream->Finish().ok());
  }
  ASSERT_EQ(server.stop(), 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const auto lines = lines_of(server.stderr_text());
  // Every line of the server's log is levelled and timestamped. (guffd_main's own messages,
  // "guffd: ..." before the log exists, are not the server's.)
  const std::regex stamp("^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:.]{12} [a-z]+ guffd: ");
  for (const std::string& l : lines)
    if (l.rfind("guffd: ", 0) != 0) {
      EXPECT_TRUE(std::regex_search(l, stamp)) << l;
    }
  EXPECT_EQ(count_containing(lines, "warning guffd: NO AUTHENTICATION"), 1u);
  EXPECT_EQ(count_containing(lines, "info guffd: serving 127.0.0.1:" + std::to_string(server.port()) + " "), 1u);
  // A burst of 20, then at most one a second: the whole run took `seconds`.
  const size_t logged = count_containing(lines, "rejected Spawn from ipv4:127.0.0.1:");
  EXPECT_GE(logged, 20u);
  EXPECT_LE(static_cast<double>(logged), 20.0 + seconds + 1.0);
  EXPECT_EQ(count_containing(lines, "INVALID_ARGUMENT \"type must be 1..128 characters\""), logged);
  // Nothing is lost without a trace: every rejection was written or counted.
  EXPECT_EQ(logged + suppressed_in(lines, "rejected call"), 500u);
  EXPECT_LE(static_cast<double>(lines.size()), 20.0 + 2.0 * (seconds + 1.0) + 8.0) << server.stderr_text();
  EXPECT_EQ(count_containing(lines, "stream 1 start: peer=ipv4:127.0.0.1:"), 1u);
  EXPECT_EQ(count_containing(lines, "stream 1 end: status=OK"), 1u);
  EXPECT_EQ(count_containing(lines, "info guffd: stopped"), 1u);
}

TEST(GuffdLog, AuthFailuresNameThePeerMethodAndReasonNeverTheToken) {
  const std::string dir = temp_dir("guffd-log-auth");
  const std::string good = "s3cret-token-for-the-log-test", bad = "wrong-guess-for-the-log-test";
  { std::ofstream(dir + "/tokens.txt") << good << "\n"; }
  LoggedGuffd server(dir, {"--token-file", dir + "/tokens.txt"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::GetServerInfoRequest req;
  guff::v1::ServerInfo info;
  EXPECT_EQ(stub->GetServerInfo(context(bad).get(), req, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(stub->GetServerInfo(context().get(), req, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(stub->GetServerInfo(context(good).get(), req, &info).ok());
  EXPECT_EQ(info.version(), "0.1.0");  // project(guff VERSION ...)
  // A refusal after authentication: the method and the status.
  guff::v1::DespawnRequest despawn;
  despawn.set_id(424242);
  guff::v1::DespawnReply dr;
  EXPECT_EQ(stub->Despawn(context(good).get(), despawn, &dr).error_code(), grpc::StatusCode::NOT_FOUND);
  ASSERT_EQ(server.stop(), 0);
  const std::string text = server.stderr_text();
  const auto lines = lines_of(text);
  EXPECT_EQ(count_containing(lines, "auth failure: peer=ipv4:127.0.0.1:"), 2u) << text;
  EXPECT_EQ(count_containing(lines, "method=GetServerInfo reason=unknown token"), 1u) << text;
  EXPECT_EQ(count_containing(lines, "method=GetServerInfo reason=missing 'authorization: Bearer <token>' metadata"), 1u)
      << text;
  EXPECT_EQ(count_containing(lines, "rejected Despawn from ipv4:127.0.0.1:"), 1u) << text;
  EXPECT_EQ(count_containing(lines, "NOT_FOUND \"no character 424242\""), 1u) << text;
  EXPECT_EQ(text.find(good), std::string::npos) << text;
  EXPECT_EQ(text.find(bad), std::string::npos) << text;
}

}  // namespace
}  // namespace guff::test
