// guffd's config file and flags: the parser (server/guffd_config.h), the flags over it
// (server/guffd_flags.h) and the real guffd reading both.
#include "guffd_config.h"
#include "guffd_flags.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "net/net_support.h"

namespace guff::test {
namespace {

using server::GuffdConfig;

Result<GuffdConfig> parse(const std::string& text, const std::string& base_dir = "/etc/guff") {
  return server::parse_guffd_config(text, "guffd.json", base_dir);
}

// The message of a failed parse ("" when it parsed).
std::string error_of(const std::string& text) {
  auto r = parse(text);
  return r.ok() ? std::string() : r.error().to_string();
}

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

TEST(GuffdConfig, DefaultsAreTheServerDefaults) {
  const GuffdConfig c;
  const server::ServerOptions o;
  EXPECT_EQ(c.listen, o.listen);
  EXPECT_EQ(c.tick_rate, o.tick_rate);
  EXPECT_EQ(c.max_fps, o.max_fps);
  EXPECT_EQ(c.max_streams, o.max_streams);
  EXPECT_EQ(c.threads, o.world_threads);
  EXPECT_EQ(c.demo, o.demo);
  EXPECT_EQ(c.demo_soldiers, o.demo_soldiers);
  auto empty = parse("{}");
  ASSERT_TRUE(empty.ok()) << empty.error().to_string();
  EXPECT_EQ(*empty, c);
}

TEST(GuffdConfig, EverySettingIsRead) {
  auto r = parse(R"({
    "format": "guff.guffd.config.v1",
    "listen": "0.0.0.0:9000", "tick_rate": 30.5, "max_fps": 50, "max_streams": 7, "threads": 2,
    "demo": true, "demo_soldiers": 3,
    "token_file": "tokens.txt", "tls_cert": "tls/server.pem", "tls_key": "/abs/server.key",
    "snapshot_in": "../state/in.snap", "snapshot_out": null, "http": "0.0.0.0:9001"
  })");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->listen, "0.0.0.0:9000");
  EXPECT_EQ(r->tick_rate, 30.5);
  EXPECT_EQ(r->max_fps, 50.0);
  EXPECT_EQ(r->max_streams, 7);
  EXPECT_EQ(r->threads, 2);
  EXPECT_TRUE(r->demo);
  EXPECT_EQ(r->demo_soldiers, 3);
  // Relative paths resolve against the file's directory; absolute ones are kept.
  EXPECT_EQ(r->token_file, "/etc/guff/tokens.txt");
  EXPECT_EQ(r->tls_cert, "/etc/guff/tls/server.pem");
  EXPECT_EQ(r->tls_key, "/abs/server.key");
  EXPECT_EQ(r->snapshot_in, "/etc/state/in.snap");
  EXPECT_EQ(r->snapshot_out, "");
  const server::ServerOptions o = server::to_server_options(*r, {"t1"});
  EXPECT_EQ(o.listen, "0.0.0.0:9000");
  EXPECT_EQ(o.tick_rate, 30.5);
  EXPECT_EQ(o.world_threads, 2);
  EXPECT_EQ(o.demo_soldiers, 3);
  EXPECT_EQ(o.tls_key, "/abs/server.key");
  EXPECT_EQ(o.http, "0.0.0.0:9001");
  ASSERT_EQ(o.tokens.size(), 1u);
  for (const char* off : {R"({"http": "off"})", R"({"http": null})", R"({"http": ""})"}) {
    auto h = parse(off);
    ASSERT_TRUE(h.ok()) << off;
    EXPECT_EQ(h->http, std::string(off).find("off") != std::string::npos ? "off" : "") << off;
  }
}

TEST(GuffdConfig, ErrorsNameFileLineColumnAndKey) {
  EXPECT_EQ(error_of("{\n  \"tick_rate\": 30,\n  \"tick-rate\": 5\n}"),
            "guffd.json:3:3: unknown key \"tick-rate\" (did you mean \"tick_rate\"?)");
  EXPECT_EQ(error_of("{\"colour\": 1}"), "guffd.json:1:2: unknown key \"colour\"");
  EXPECT_EQ(error_of("{\"tick_rate\": \"60\"}"),
            "guffd.json:1:15: tick_rate: expected a number, got the string \"60\"");
  EXPECT_EQ(error_of("{\"tick_rate\": 0}"), "guffd.json:1:15: tick_rate: must be in [1, 1000], got 0");
  EXPECT_EQ(error_of("{\"max_fps\": 1e9}"), "guffd.json:1:13: max_fps: must be in [1, 1000], got 1000000000");
  EXPECT_EQ(error_of("{\"max_streams\": 2.5}"), "guffd.json:1:17: max_streams: expected an integer, got 2.5");
  EXPECT_EQ(error_of("{\"max_streams\": 0}"), "guffd.json:1:17: max_streams: must be in [1, 100000], got 0");
  EXPECT_EQ(error_of("{\"threads\": 65}"), "guffd.json:1:13: threads: must be in [1, 64], got 65");
  EXPECT_EQ(error_of("{\"demo_soldiers\": -1}"), "guffd.json:1:19: demo_soldiers: must be in [0, 10000], got -1");
  EXPECT_EQ(error_of("{\"demo\": 1}"), "guffd.json:1:10: demo: expected true or false, got the number 1");
  EXPECT_EQ(error_of("{\"demo\": \"yes\"}"), "guffd.json:1:10: demo: expected true or false, got the string \"yes\"");
  EXPECT_EQ(error_of("{\"token_file\": 3}"),
            "guffd.json:1:16: token_file: expected a path (a string) or null, got the number 3");
  EXPECT_EQ(error_of("{\"tls_cert\": [\"a\"]}"),
            "guffd.json:1:14: tls_cert: expected a path (a string) or null, got an array");
  EXPECT_EQ(error_of("{\"listen\": \"7777\"}"),
            "guffd.json:1:12: listen: expected HOST:PORT with a port in 0..65535, got the string \"7777\"");
  EXPECT_EQ(error_of("{\"listen\": \"h:70000\"}"),
            "guffd.json:1:12: listen: expected HOST:PORT with a port in 0..65535, got the string \"h:70000\"");
  EXPECT_EQ(error_of("{\"format\": \"guff.guffd.config.v2\"}"),
            "guffd.json:1:12: format: expected \"guff.guffd.config.v1\", got the string \"guff.guffd.config.v2\"");
  EXPECT_EQ(error_of("{\"threads\": 1,\n \"threads\": 2}"),
            "guffd.json:2:2: duplicate key \"threads\" (first at line 1)");
  EXPECT_EQ(error_of("[1, 2]"), "guffd.json:1:1: a guffd config is one JSON object, got an array");
}

TEST(GuffdConfig, MalformedJsonIsReportedWhereItBreaks) {
  EXPECT_EQ(error_of(""), "guffd.json:1:1: invalid JSON: expected a value, got the end of the file");
  EXPECT_EQ(error_of("{\"demo\": true,}"), "guffd.json:1:15: invalid JSON: expected a string key");
  EXPECT_EQ(error_of("{\n  \"demo\": true\n  \"threads\": 2\n}"),
            "guffd.json:3:3: invalid JSON: expected ',' or '}', got '\"'");
  EXPECT_EQ(error_of("{\"demo\" true}"), "guffd.json:1:9: invalid JSON: expected ':' after the key");
  EXPECT_EQ(error_of("{\"tick_rate\": 01}"), "guffd.json:1:16: invalid JSON: expected ',' or '}', got '1'");
  EXPECT_EQ(error_of("{\"tick_rate\": 1e999}"), "guffd.json:1:15: invalid JSON: number out of range");
  EXPECT_EQ(error_of("{\"tick_rate\": .5}"), "guffd.json:1:15: invalid JSON: expected a value, got '.'");
  EXPECT_EQ(error_of("{\"listen\": \"a\nb\"}"),
            "guffd.json:1:14: invalid JSON: control character in a string (escape it)");
  EXPECT_EQ(error_of("{\"listen\": \"\\x\"}"), "guffd.json:1:14: invalid JSON: unknown escape '\\x'");
  EXPECT_EQ(error_of("{\"listen\": \"abc"), "guffd.json:1:16: invalid JSON: unterminated string");
  EXPECT_EQ(error_of("{} {}"), "guffd.json:1:4: invalid JSON: unexpected text after the JSON value");
  EXPECT_EQ(error_of("{\"demo\": tru}"), "guffd.json:1:10: invalid JSON: expected a value, got 't'");
  std::string deep = "{\"tls_cert\": " + std::string(40, '[') + std::string(40, ']') + "}";
  EXPECT_EQ(error_of(deep), "guffd.json:1:45: invalid JSON: nested deeper than 32 levels");
}

TEST(GuffdConfig, StringEscapesDecodeToUtf8) {
  auto r = parse(R"({"token_file": "t\u00e9st\ud83d\ude00\/x\\y", "listen": "[::]:0"})", "/d");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->token_file, "/d/t\xc3\xa9st\xf0\x9f\x98\x80/x\\y");
  EXPECT_EQ(r->listen, "[::]:0");
  EXPECT_NE(error_of(R"({"token_file": "\ud83d"})"), "");  // a lone high surrogate
  EXPECT_NE(error_of(R"({"token_file": "\ude00"})"), "");  // a lone low surrogate
}

// The reader is guff/base/json_reader.h: text that is not UTF-8 is an error where it breaks.
TEST(GuffdConfig, InvalidUtf8IsRejected) {
  EXPECT_EQ(error_of("{\"token_file\": \"t\xe9st\"}"), "guffd.json:1:18: invalid JSON: invalid UTF-8 (byte 0xE9)");
  EXPECT_EQ(error_of("{\n  \"types\": [\"a\xed\xa0\x80.json\"]}"),
            "guffd.json:2:15: invalid JSON: invalid UTF-8 (byte 0xED)");  // an encoded surrogate
  EXPECT_EQ(error_of("{\"k\xff\": 1}"), "guffd.json:1:4: invalid JSON: invalid UTF-8 (byte 0xFF)");
}

TEST(GuffdConfig, FlagsOverrideWithTheSameChecks) {
  auto r = parse(R"({"tick_rate": 30, "demo": true, "token_file": "tokens.txt"})");
  ASSERT_TRUE(r.ok());
  GuffdConfig c = *r;
  ASSERT_TRUE(server::apply_guffd_flag(c, "tick-rate", "20").ok());
  ASSERT_TRUE(server::apply_guffd_flag(c, "no-demo", "").ok());
  ASSERT_TRUE(server::apply_guffd_flag(c, "max-streams", "9").ok());
  EXPECT_EQ(c.tick_rate, 20.0);
  EXPECT_FALSE(c.demo);
  EXPECT_EQ(c.max_streams, 9);
  EXPECT_EQ(c.token_file, "/etc/guff/tokens.txt");  // untouched by the flags
  // Relative paths given as flags resolve against the working directory.
  ASSERT_TRUE(server::apply_guffd_flag(c, "snapshot-out", "out.snap").ok());
  EXPECT_EQ(c.snapshot_out, (std::filesystem::current_path() / "out.snap").string());
  auto bad = [&](const std::string& flag, const std::string& value) {
    GuffdConfig copy = c;
    auto applied = server::apply_guffd_flag(copy, flag, value);
    EXPECT_EQ(copy, c) << "a rejected flag must not change the config";
    return applied.ok() ? std::string() : applied.error().to_string();
  };
  EXPECT_EQ(bad("tick-rate", "fast"), "--tick-rate needs a number, got 'fast'");
  EXPECT_EQ(bad("tick-rate", "60hz"), "--tick-rate needs a number, got '60hz'");
  EXPECT_EQ(bad("tick-rate", ""), "--tick-rate needs a number, got ''");
  EXPECT_EQ(bad("tick-rate", "5000"), "--tick-rate: must be in [1, 1000], got 5000");
  EXPECT_EQ(bad("threads", "1.5"), "--threads: expected an integer, got 1.5");
  EXPECT_EQ(bad("listen", "nowhere"),
            "--listen: expected HOST:PORT with a port in 0..65535, got the string \"nowhere\"");
  EXPECT_EQ(bad("no-threads", ""), "unknown option --no-threads");
  EXPECT_EQ(bad("http", "nowhere"),
            "--http: expected HOST:PORT with a port in 0..65535, \"off\" or null, got the string \"nowhere\"");
  EXPECT_EQ(bad("threads", " 2"), "--threads needs a number, got ' 2'");
  EXPECT_EQ(bad("tick-rate", "nan"), "--tick-rate needs a number, got 'nan'");
  EXPECT_EQ(bad("log-level", "loud"),
            "--log-level: expected one of trace, debug, info, warn, error, off, got the string \"loud\"");
  ASSERT_TRUE(server::apply_guffd_flag(c, "log-level", "debug").ok());
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(server::to_server_options(c, {}).log_level, "debug");
  // Every setting has a flag: each key the printed config holds, with '-' for '_'.
  const auto values = server::guffd_value_flags();
  const auto bools = server::guffd_bool_flags();
  EXPECT_EQ(values.size() + bools.size(), 20u);  // 18 with values, --demo and --no-demo
  const std::string printed = server::guffd_config_json(GuffdConfig{});
  int keys = 0;
  for (size_t at = printed.find("\n  \""); at != std::string::npos; at = printed.find("\n  \"", at + 1)) {
    std::string key = printed.substr(at + 4, printed.find('"', at + 4) - at - 4);
    if (key == "format") continue;
    ++keys;
    std::replace(key.begin(), key.end(), '_', '-');
    EXPECT_TRUE(std::find(values.begin(), values.end(), key) != values.end() ||
                std::find(bools.begin(), bools.end(), key) != bools.end())
        << key;
  }
  EXPECT_EQ(keys, 19);
  // snapshot_download_seconds: 1 .. 3600 (a binary snapshot call still running then is cancelled).
  EXPECT_EQ(bad("snapshot-download-seconds", "0.5"), "--snapshot-download-seconds: must be in [1, 3600], got 0.5");
  EXPECT_EQ(bad("snapshot-download-seconds", "4000"), "--snapshot-download-seconds: must be in [1, 3600], got 4000");
  ASSERT_TRUE(server::apply_guffd_flag(c, "snapshot-download-seconds", "30").ok());
  EXPECT_EQ(server::to_server_options(c, {}).snapshot_download_seconds, 30.0);
  EXPECT_EQ(GuffdConfig{}.snapshot_download_seconds, 120.0);
  // snapshot_every: seconds, 0 (off) .. 86400, and it needs snapshot_out.
  EXPECT_EQ(bad("snapshot-every", "-1"), "--snapshot-every: must be in [0, 86400], got -1");
  ASSERT_TRUE(server::apply_guffd_flag(c, "snapshot-every", "2.5").ok());
  EXPECT_EQ(server::to_server_options(c, {}).snapshot_every, 2.5);
  GuffdConfig without_out;
  without_out.snapshot_every = 5;
  EXPECT_FALSE(server::check_guffd_config(without_out, "").ok());
}

TEST(GuffdConfig, FlagsApplyInCommandLineOrder) {
  GuffdConfig c;
  ASSERT_TRUE(server::apply_guffd_flags(c, {{"no-demo", ""}, {"demo", ""}}).ok());
  EXPECT_TRUE(c.demo);  // the later one wins
  ASSERT_TRUE(server::apply_guffd_flags(c, {{"demo", ""}, {"no-demo", ""}}).ok());
  EXPECT_FALSE(c.demo);
  ASSERT_TRUE(server::apply_guffd_flags(c, {{"tick-rate", "20"}, {"max-fps", "50"}, {"tick-rate", "30"}}).ok());
  EXPECT_EQ(c.tick_rate, 30.0);
  EXPECT_EQ(c.max_fps, 50.0);
  // The first bad flag stops it, naming itself; the flags before it were applied.
  auto bad = server::apply_guffd_flags(c, {{"threads", "2"}, {"threads", "0"}, {"threads", "3"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "--threads: must be in [1, 64], got 0");
  EXPECT_EQ(c.threads, 2);
}

TEST(GuffdConfig, TlsCertAndKeyGoTogether) {
  auto r = parse(R"({"tls_cert": "server.pem"})");
  ASSERT_TRUE(r.ok());
  auto checked = server::check_guffd_config(*r, "guffd.json");
  ASSERT_FALSE(checked.ok());
  EXPECT_EQ(checked.error().to_string(),
            "guffd.json: tls_cert and tls_key (--tls-cert, --tls-key) go together: tls_cert is set, the other is not");
  GuffdConfig c = *r;
  ASSERT_TRUE(server::apply_guffd_flag(c, "tls-key", "/k.pem").ok());
  EXPECT_TRUE(server::check_guffd_config(c, "guffd.json").ok());
}

TEST(GuffdConfig, PrintedConfigReadsBackTheSame) {
  auto r = parse(R"({"listen": "0.0.0.0:1", "tick_rate": 33.25, "max_fps": 0.1e2, "threads": 3, "demo": true,
                     "tls_cert": "a \"quoted\" path", "tls_key": "k"})");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const std::string printed = server::guffd_config_json(*r);
  EXPECT_EQ(printed.rfind("{\n  \"format\": \"guff.guffd.config.v1\",\n  \"listen\": \"0.0.0.0:1\",\n", 0), 0u)
      << printed;
  EXPECT_NE(printed.find("\"snapshot_in\": null"), std::string::npos) << printed;
  auto again = parse(printed, "/elsewhere");  // absolute paths do not move with the file
  ASSERT_TRUE(again.ok()) << again.error().to_string() << "\n" << printed;
  EXPECT_EQ(*again, *r);
}

TEST(GuffdConfig, LoadResolvesAgainstTheFilesDirectory) {
  const std::string dir = temp_dir("guffd-config");
  std::filesystem::create_directories(dir + "/conf");
  write(dir + "/conf/guffd.json", R"({"token_file": "tokens.txt", "snapshot_out": "../state/out.snap"})");
  auto r = server::load_guffd_config(dir + "/conf/guffd.json");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const auto canonical = std::filesystem::path(dir).lexically_normal();
  EXPECT_EQ(r->token_file, (canonical / "conf/tokens.txt").string());
  EXPECT_EQ(r->snapshot_out, (canonical / "state/out.snap").string());
  auto missing = server::load_guffd_config(dir + "/none.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().to_string(), dir + "/none.json: cannot read the config file (no such file)");
  auto directory = server::load_guffd_config(dir + "/conf");
  EXPECT_FALSE(directory.ok());
}

TEST(GuffdConfig, TokenFile) {
  const std::string dir = temp_dir("guffd-tokens");
  write(dir + "/tokens", "# comment\nalpha  \r\n\nbeta\n");
  auto t = server::read_token_file(dir + "/tokens");
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(*t, (std::vector<std::string>{"alpha", "beta"}));
  write(dir + "/empty", "# nothing\n\n");
  auto e = server::read_token_file(dir + "/empty");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().to_string(), dir + "/empty: the token file holds no token");
  EXPECT_FALSE(server::read_token_file(dir + "/absent").ok());
}

// ---- the real guffd with a config file ---------------------------------------------------------

guff::v1::ServerInfo server_info(const Guffd& server, const std::string& token, grpc::Status* status = nullptr) {
  guff::v1::ServerInfo info;
  const grpc::Status s = server.stub()->GetServerInfo(context(5, token).get(), {}, &info);
  if (status) *status = s;
  else EXPECT_TRUE(s.ok()) << s.error_message();
  return info;
}

TEST(GuffdConfigE2e, ServerRunsWithTheFilesSettings) {
  const std::string dir = temp_dir("guffd-config-e2e");
  write(dir + "/tokens.txt", "secret-one\n");
  // A relative token file (resolved against the config's directory, not guffd's working directory);
  // "listen" is overridden by the harness's --listen 127.0.0.1:0.
  write(dir + "/guffd.json", R"({"listen": "127.0.0.1:1", "tick_rate": 30, "max_fps": 50, "max_streams": 7,
                                 "demo": true, "demo_soldiers": 3, "token_file": "tokens.txt"})");
  Guffd server({"--config", dir + "/guffd.json"});
  ASSERT_GT(server.port(), 0);
  grpc::Status status;
  server_info(server, "", &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  const guff::v1::ServerInfo info = server_info(server, "secret-one");
  EXPECT_EQ(info.tick_rate_hz(), 30u);
  EXPECT_EQ(info.max_fps(), 50.0);
  EXPECT_EQ(info.max_streams(), 7u);
  EXPECT_TRUE(info.auth_required());
  guff::v1::Snapshot snap;
  ASSERT_TRUE(server.stub()->GetSnapshot(context(5, "secret-one").get(), {}, &snap).ok());
  EXPECT_EQ(snap.characters_size(), 3);
  EXPECT_EQ(snap.entities_size(), 1);  // the demo's enemy
  EXPECT_EQ(server.stop(), 0);
}

TEST(GuffdConfigE2e, FlagsOverrideTheFile) {
  const std::string dir = temp_dir("guffd-config-override");
  write(dir + "/guffd.json", R"({"tick_rate": 30, "max_streams": 7, "demo": true, "demo_soldiers": 3})");
  Guffd server({"--config", dir + "/guffd.json", "--tick-rate", "20", "--no-demo"});
  ASSERT_GT(server.port(), 0);
  const guff::v1::ServerInfo info = server_info(server, "");
  EXPECT_EQ(info.tick_rate_hz(), 20u);  // the flag
  EXPECT_EQ(info.max_streams(), 7u);    // the file
  EXPECT_FALSE(info.auth_required());
  guff::v1::Snapshot snap;
  ASSERT_TRUE(server.stub()->GetSnapshot(context().get(), {}, &snap).ok());
  EXPECT_EQ(snap.characters_size(), 0);  // --no-demo beat "demo": true
  EXPECT_EQ(server.stop(), 0);
}

TEST(GuffdConfigE2e, LaterFlagsWinWhereverTheConfigFlagIs) {
  const std::string dir = temp_dir("guffd-config-order");
  write(dir + "/guffd.json", R"({"tick_rate": 30, "demo": false})");
  const std::string guffd = bin_path("guffd");
  std::string out, err;
  auto printed = [&](const std::string& flags) {
    EXPECT_EQ(run_command(guffd + " " + flags + " --print-config", &out, &err), 0) << flags << ": " << err;
    auto c = server::parse_guffd_config(out, "printed", "/unused");
    EXPECT_TRUE(c.ok()) << out;
    return c.ok() ? *c : GuffdConfig{};
  };
  EXPECT_TRUE(printed("--no-demo --demo").demo);
  EXPECT_FALSE(printed("--demo --no-demo").demo);
  EXPECT_EQ(printed("--tick-rate 20 --tick-rate 40").tick_rate, 40.0);
  // The file comes first even when --config is last on the command line.
  const GuffdConfig c = printed("--demo --tick-rate 50 --config " + dir + "/guffd.json");
  EXPECT_TRUE(c.demo);
  EXPECT_EQ(c.tick_rate, 50.0);
  EXPECT_EQ(printed("--config " + dir + "/guffd.json").tick_rate, 30.0);
  EXPECT_EQ(printed("--log-level warn").log_level, "warn");
  // Unknown options and stray arguments are errors.
  EXPECT_EQ(run_command(guffd + " --no-threads --print-config", &out, &err), 1);
  EXPECT_NE(err.find("guffd: unknown option --no-threads"), std::string::npos) << err;
  EXPECT_EQ(run_command(guffd + " extra --print-config", &out, &err), 1);
  EXPECT_NE(err.find("guffd: unexpected argument 'extra'"), std::string::npos) << err;
  EXPECT_EQ(run_command(guffd + " --threads 1.5 --print-config", &out, &err), 1);
  EXPECT_NE(err.find("guffd: --threads: expected an integer, got 1.5"), std::string::npos) << err;
}

TEST(GuffdConfigE2e, BadFilesExitOneWithTheMessage) {
  const std::string dir = temp_dir("guffd-config-bad");
  const std::string guffd = bin_path("guffd");
  struct Case {
    const char* name;
    const char* text;
    const char* message;
  };
  for (const Case& c : {
           Case{"unknown.json", "{\n  \"tick_rate\": 30,\n  \"max_sreams\": 4\n}",
                "unknown.json:3:3: unknown key \"max_sreams\" (did you mean \"max_streams\"?)"},
           Case{"type.json", "{\"threads\": \"2\"}",
                "type.json:1:13: threads: expected an integer, got the string \"2\""},
           Case{"range.json", "{\"max_fps\": 5000}", "range.json:1:13: max_fps: must be in [1, 1000], got 5000"},
           Case{"syntax.json", "{\"demo\": true,,}", "syntax.json:1:15: invalid JSON: expected a string key"},
           Case{"tls.json", "{\"tls_key\": \"k.pem\"}",
                "tls.json: tls_cert and tls_key (--tls-cert, --tls-key) go together"},
       }) {
    write(dir + "/" + c.name, c.text);
    std::string out, err;
    // A bad file fails before binding, even with --print-config.
    for (const char* extra : {"", " --print-config"}) {
      EXPECT_EQ(run_command(guffd + " --listen 127.0.0.1:0 --config " + dir + "/" + c.name + extra, &out, &err), 1)
          << c.name << extra;
      EXPECT_NE(err.find(std::string("guffd: ") + dir + "/" + c.message), std::string::npos) << c.name << ": " << err;
      EXPECT_EQ(out.find("listening on"), std::string::npos) << out;
    }
  }
  std::string out, err;
  EXPECT_EQ(run_command(guffd + " --config " + dir + "/absent.json", &out, &err), 1);
  EXPECT_NE(err.find("absent.json: cannot read the config file"), std::string::npos) << err;
  write(dir + "/notokens.json", "{\"token_file\": \"no-such-tokens\"}");
  EXPECT_EQ(run_command(guffd + " --listen 127.0.0.1:0 --config " + dir + "/notokens.json", &out, &err), 1);
  EXPECT_NE(err.find(dir + "/no-such-tokens: cannot read the token file"), std::string::npos) << err;
  EXPECT_EQ(run_command(guffd + " --tick-rate 0", &out, &err), 1);
  EXPECT_NE(err.find("--tick-rate: must be in [1, 1000], got 0"), std::string::npos) << err;
}

TEST(GuffdConfigE2e, PrintConfigShowsTheEffectiveSettings) {
  const std::string dir = temp_dir("guffd-print-config");
  write(dir + "/guffd.json", R"({"tick_rate": 30, "token_file": "tokens.txt"})");
  std::string out, err;
  ASSERT_EQ(run_command(bin_path("guffd") + " --config " + dir + "/guffd.json --max-fps 90 --print-config", &out, &err),
            0)
      << err;
  auto printed = server::parse_guffd_config(out, "printed", "/unused");
  ASSERT_TRUE(printed.ok()) << printed.error().to_string() << "\n" << out;
  EXPECT_EQ(printed->tick_rate, 30.0);
  EXPECT_EQ(printed->max_fps, 90.0);
  EXPECT_EQ(printed->token_file, (std::filesystem::path(dir).lexically_normal() / "tokens.txt").string());
  EXPECT_EQ(out.find("listening on"), std::string::npos);  // printing does not serve
  // With no file, the defaults.
  ASSERT_EQ(run_command(bin_path("guffd") + " --print-config", &out, &err), 0) << err;
  EXPECT_EQ(out, server::guffd_config_json(GuffdConfig{}));
}

}  // namespace
}  // namespace guff::test
