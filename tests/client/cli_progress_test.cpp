// The guff CLI's progress line (client/progress.h): its text, its "time left", its throttling on an
// injected clock, when it is shown (a terminal, no --json); end to end, that a run whose stderr is
// not a terminal prints none (and, as the control, that one on a pseudo-terminal does); and the
// CLI's strict numbers.
#include "../../client/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "net/net_support.h"
#include "support/test_support.h"

namespace guff::test {
namespace {

using cli::Progress;

TEST(CliProgress, LineText) {
  EXPECT_EQ(Progress::format("record", 12.3, 369, "frames", 17.7), "record: 12.3 s, 369 frames (30.0/s), 17.7 s left");
  EXPECT_EQ(Progress::format("load", 2.0, 120, "frames", -1.0), "load: 2.0 s, 120 frames (60.0/s)");
  EXPECT_EQ(Progress::format("tune", 0.0, 0, "keyframes", -1.0), "tune: 0.0 s, 0 keyframes (0.0/s)");
}

TEST(CliProgress, TimeLeftIsTheSoonestKnownLimit) {
  EXPECT_EQ(Progress::estimate_left(12.3, 369, 0, 0, -1), -1.0);            // nothing known
  EXPECT_DOUBLE_EQ(Progress::estimate_left(12.0, 360, 30, 0, -1), 18.0);    // --seconds 30
  EXPECT_DOUBLE_EQ(Progress::estimate_left(10.0, 300, 0, 900, -1), 20.0);   // --frames 900 at 30/s
  EXPECT_DOUBLE_EQ(Progress::estimate_left(10.0, 300, 30, 900, -1), 20.0);  // both: the sooner
  EXPECT_DOUBLE_EQ(Progress::estimate_left(10.0, 300, 15, 900, -1), 5.0);
  EXPECT_DOUBLE_EQ(Progress::estimate_left(4.0, 7, 0, 0, 0.25), 12.0);  // a quarter done in 4 s
  EXPECT_EQ(Progress::estimate_left(40.0, 1200, 30, 0, -1), 0.0);       // never negative
  EXPECT_EQ(Progress::estimate_left(0.0, 0, 0, 900, -1), -1.0);         // no rate yet
}

TEST(CliProgress, ShownOnATerminalWithoutJson) {
  EXPECT_TRUE(cli::progress_wanted(true, false));
  EXPECT_FALSE(cli::progress_wanted(true, true));
  EXPECT_FALSE(cli::progress_wanted(false, false));
  EXPECT_FALSE(cli::progress_wanted(false, true));
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A Progress writing into memory on a clock the test moves.
struct Captured {
  char* data = nullptr;
  size_t size = 0;
  std::FILE* file = open_memstream(&data, &size);
  double now = 100.0;
  ~Captured() {
    if (file) std::fclose(file);
    std::free(data);
  }
  std::string text() {
    std::fflush(file);
    return std::string(data, size);
  }
};

TEST(CliProgress, RedrawsAtMostFourTimesASecondAndErasesItself) {
  Captured c;
  ASSERT_NE(c.file, nullptr);
  {
    Progress p(
        "record", "frames", true, [&c] { return c.now; }, c.file);
    p.set_time_limit(30.0);
    p.update(0);  // the first update draws at once
    EXPECT_EQ(p.draws(), 1);
    for (int frame = 1; frame <= 30; ++frame) {  // 30 frames over one second
      c.now += 1.0 / 30.0;
      p.update(frame);
    }
    EXPECT_EQ(p.draws(), 4);  // 0, ~0.27, ~0.53, ~0.8 s: every 0.25 s at most
    EXPECT_TRUE(ends_with(c.text(), "\rrecord: 0.8 s, 24 frames (30.0/s), 29.2 s left\x1b[K")) << c.text();
    p.finish();
    EXPECT_TRUE(ends_with(c.text(), "\r\x1b[K"));  // erased
    const size_t after = c.text().size();
    c.now += 1.0;
    p.update(31);  // finished: silent
    EXPECT_EQ(c.text().size(), after);
  }
  // Disabled (not a terminal, or --json): nothing at all, not even the erase.
  Captured quiet;
  {
    Progress p(
        "record", "frames", false, [&quiet] { return quiet.now; }, quiet.file);
    for (int i = 0; i < 10; ++i) {
      quiet.now += 1.0;
      p.update(i);
    }
    EXPECT_EQ(p.draws(), 0);
  }
  EXPECT_EQ(quiet.text(), "");
}

TEST(CliProgress, ClearErasesAndTheNextDueUpdateRedraws) {
  Captured c;
  Progress p(
      "replay", "frames", true, [&c] { return c.now; }, c.file);
  p.update(1);
  p.clear();
  EXPECT_TRUE(ends_with(c.text(), "\r\x1b[K"));
  c.now += 0.1;
  p.update(2);  // not due yet
  EXPECT_EQ(p.draws(), 1);
  c.now += 0.2;
  p.update(3);
  EXPECT_EQ(p.draws(), 2);
}

// ---- end to end ------------------------------------------------------------------------------------

bool has_script() {
  std::string out;
  return run_command("command -v script", &out) == 0;
}

TEST(CliProgressE2e, NoProgressUnlessStderrIsATerminal) {
  const std::string dir = temp_dir("cli-progress");
  const std::string guff = bin_path("guff");
  std::string out, err;
  ASSERT_EQ(run_command(guff + " sample " + dir + " --quiet", &out, &err), 0) << err;
  const std::string analyze = guff + " tune analyze " + dir + "/soldier.md5mesh " + dir + "/walk.md5anim";
  ASSERT_EQ(run_command(analyze, &out, &err), 0) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << err;
  EXPECT_EQ(err.find("keyframes ("), std::string::npos) << err;
  EXPECT_NE(out.find("combined"), std::string::npos) << out;

  Guffd server({"--demo", "--demo-soldiers", "2"});
  ASSERT_GT(server.port(), 0);
  const std::string record =
      guff + " record --server " + server.address() + " --fps 30 --frames 10 -o " + dir + "/r.guffrec";
  ASSERT_EQ(run_command(record, &out, &err), 0) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << err;
  EXPECT_EQ(err.find("frames (", 0), std::string::npos) << err;
  EXPECT_NE(err.find("guff record: 10 frames"), std::string::npos) << err;  // the summary stays

  // The control: on a pseudo-terminal the same commands draw the line (and --json silences it).
  if (!has_script()) GTEST_SKIP() << "no script(1) for a pseudo-terminal";
  ASSERT_EQ(run_command("script -qec '" + analyze + " >/dev/null' /dev/null", &out, &err), 0) << err;
  EXPECT_NE(out.find("\rtune skinning walk: "), std::string::npos) << out;
  EXPECT_NE(out.find(" keyframes ("), std::string::npos) << out;
  ASSERT_EQ(run_command("script -qec '" + record + " >/dev/null' /dev/null", &out, &err), 0) << err;
  EXPECT_NE(out.find("\rrecord: "), std::string::npos) << out;
  EXPECT_NE(out.find(" s left"), std::string::npos) << out;  // --frames 10 gives an estimate
  ASSERT_EQ(run_command("script -qec '" + record + " --json >/dev/null' /dev/null", &out, &err), 0) << err;
  EXPECT_EQ(out.find("\rrecord: "), std::string::npos) << out;
  EXPECT_EQ(server.stop(), 0);
}

// Numbers on the command line are read strictly and range-checked, with the flag and the value in
// the message (exit 1, before any file is read or any server is called).
TEST(CliNumbers, StrictAndRangeChecked) {
  const std::string guff = bin_path("guff");
  std::string out, err;
  const std::pair<std::string, std::string> cases[] = {
      {"tune analyze a b --timing ' 5'", "guff tune analyze: --timing needs a number, got ' 5'"},
      {"tune analyze a b --timing 5x", "--timing needs a number, got '5x'"},
      {"tune analyze a b --timing nan", "--timing needs a number, got 'nan'"},
      {"tune analyze a b --timing 0", "--timing must be in (0, 100], got 0"},
      {"tune reduce a -o b --tolerance inf", "--tolerance needs a number, got 'inf'"},
      {"record --fps 0x10 -o x", "guff record: --fps needs a number, got '0x10'"},
      {"record --frames 1.5 -o x", "--frames needs a positive count, got '1.5'"},
      {"watch --seconds -1", "guff watch: --seconds must be a positive number of seconds, got -1"},
      {"load --clients 1001", "guff load: --clients must be in [1, 1000], got 1001"},
      {"load --clients 2e1", "--clients needs an integer, got '2e1'"},
      {"despawn 1x", "guff despawn: ID needs a character id, got '1x'"},
      {"snapshot --timeout ' 5'", "--timeout needs seconds in (0, 3600], got ' 5'"},
      {"spawn --x 5 --y", "--y"},
      {"frobnicate", "guff: unknown command 'frobnicate'"},
  };
  for (const auto& [args, message] : cases) {
    EXPECT_EQ(run_command(guff + " " + args, &out, &err), 1) << args;
    EXPECT_NE(err.find(message), std::string::npos) << args << ": " << err;
  }
}

}  // namespace
}  // namespace guff::test
