// Tokens against the real guffd: the token file's syntax (trimmed both sides, indented comments,
// empty lines), its warnings, and reloading it on SIGHUP without dropping streams.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "guffd_config.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// A guffd whose stderr (its log) goes to `log_path`: this process's stderr points there while
// the child is forked, which inherits it.
std::unique_ptr<Guffd> guffd_logging_to(const std::string& log_path, std::vector<std::string> args) {
  std::fflush(stderr);
  const int saved = dup(2);
  const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (saved < 0 || fd < 0) return nullptr;
  dup2(fd, 2);
  close(fd);
  auto server = std::make_unique<Guffd>(std::move(args));
  dup2(saved, 2);
  close(saved);
  return server;
}

bool contains(const std::string& path, const std::string& text) {
  std::ifstream in(path, std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return all.find(text) != std::string::npos;
}

grpc::StatusCode info_code(const Guffd& server, const std::string& token) {
  guff::v1::ServerInfo info;
  return server.stub()->GetServerInfo(context(5, token).get(), {}, &info).error_code();
}

TEST(TokenFile, TrimsBothSidesAndSkipsIndentedCommentsAndEmptyLines) {
  const std::string dir = temp_dir("tokens-syntax");
  write(dir + "/tokens",
        "   tokenB-0123456789abcdef   \n"
        "  # old-token-disabled-0123456789\n"
        "\t#also a comment\n"
        "\n"
        "   \t \r\n"
        "\ttokenC-0123456789abcdef\r\n");
  std::vector<std::string> warnings;
  auto t = server::read_token_file(dir + "/tokens", &warnings);
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(*t, (std::vector<std::string>{"tokenB-0123456789abcdef", "tokenC-0123456789abcdef"}));
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

TEST(TokenFile, WarnsAboutRepeatedAndShortTokensWithoutShowingThem) {
  const std::string dir = temp_dir("tokens-warn");
  write(dir + "/tokens", "alice-0123456789abcdef\nbob\n  alice-0123456789abcdef  \nexactly-16-bytes\n");
  std::vector<std::string> warnings;
  auto t = server::read_token_file(dir + "/tokens", &warnings);
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(*t, (std::vector<std::string>{"alice-0123456789abcdef", "bob", "exactly-16-bytes"}));
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0], dir + "/tokens:2: this token is 3 bytes; tokens under 16 bytes are easy to guess");
  EXPECT_EQ(warnings[1], dir + "/tokens:3: this token repeats the one on line 1 (ignored)");
  for (const std::string& w : warnings) {
    EXPECT_EQ(w.find("alice-0123"), std::string::npos) << w;
    EXPECT_EQ(w.find(": bob"), std::string::npos) << w;
  }
}

TEST(TokenFile, OnlyCommentsAndBlanksIsNoToken) {
  const std::string dir = temp_dir("tokens-none");
  write(dir + "/tokens", "  # only a comment\n\t\n   \n");
  auto t = server::read_token_file(dir + "/tokens");
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().to_string(), dir + "/tokens: the token file holds no token");
}

// The failure of issue 13 (3): an indented token was not usable and an indented comment was live.
TEST(ServerTokens, PaddedTokensWorkAndIndentedCommentsAreNotTokens) {
  const std::string dir = temp_dir("tokens-e2e");
  write(dir + "/tokens", "   tokenB-0123456789abcdef   \n  # old-token-disabled-0123456789\n");
  Guffd server({"--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(info_code(server, "tokenB-0123456789abcdef"), grpc::StatusCode::OK);
  EXPECT_EQ(info_code(server, "   tokenB-0123456789abcdef   "), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(info_code(server, "# old-token-disabled-0123456789"), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(info_code(server, "  # old-token-disabled-0123456789"), grpc::StatusCode::UNAUTHENTICATED);
  // A prefix, an extension and the empty token are as unknown as any other guess.
  EXPECT_EQ(info_code(server, "tokenB-0123456789abcde"), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(info_code(server, "tokenB-0123456789abcdefX"), grpc::StatusCode::UNAUTHENTICATED);
  guff::v1::ServerInfo info;
  auto bare = context();
  bare->AddMetadata("authorization", "Bearer ");
  EXPECT_EQ(server.stub()->GetServerInfo(bare.get(), {}, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(server.stop(), 0);
}

// SIGHUP re-reads the token file: new calls use the new tokens at once, an open stream keeps
// running, and a file that no longer reads keeps the tokens in use.
TEST(ServerTokens, SighupReloadsTheTokenFileWithoutDroppingStreams) {
  const std::string dir = temp_dir("tokens-reload");
  const std::string file = dir + "/tokens";
  const std::string old_token = "old-token-0123456789abcdef", new_token = "new-token-0123456789abcdef";
  write(file, old_token + "\n");
  const std::string log = dir + "/guffd.log";
  auto running = guffd_logging_to(log, {"--token-file", file, "--demo", "--demo-soldiers", "2", "--tick-rate", "30"});
  ASSERT_TRUE(running);
  Guffd& server = *running;
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(info_code(server, old_token), grpc::StatusCode::OK);
  EXPECT_EQ(info_code(server, new_token), grpc::StatusCode::UNAUTHENTICATED);

  auto stub = server.stub();
  auto ctx = context(60, old_token);
  auto stream = stub->Stream(ctx.get());
  ASSERT_TRUE(stream->Write(report(30)));
  guff::v1::Frame f;
  ASSERT_TRUE(stream->Read(&f));
  const uint64_t before = f.tick();

  write(file, "# rotated\n" + new_token + "\n");
  ASSERT_EQ(kill(server.pid(), SIGHUP), 0);
  // The reload happens on the server's io thread; the new token working is the sign it is done.
  ASSERT_TRUE(wait_until([&] { return info_code(server, new_token) == grpc::StatusCode::OK; }));
  EXPECT_EQ(info_code(server, old_token), grpc::StatusCode::UNAUTHENTICATED);
  // The stream opened with the old token still gets frames of later ticks.
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(stream->Read(&f)) << "frame " << i << " after the reload";
  EXPECT_GT(f.tick(), before + 29);

  // A token file that no longer reads (here: no token in it) keeps the tokens in use.
  write(file, "# nothing\n");
  ASSERT_EQ(kill(server.pid(), SIGHUP), 0);
  ASSERT_TRUE(wait_until([&] { return contains(log, "the token file holds no token; the tokens in use stay"); }));
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(stream->Read(&f));  // the server lives on, serving
  EXPECT_EQ(info_code(server, ""), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(info_code(server, new_token), grpc::StatusCode::OK);
  EXPECT_EQ(info_code(server, old_token), grpc::StatusCode::UNAUTHENTICATED);

  ctx->TryCancel();
  (void)stream->Finish();
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
