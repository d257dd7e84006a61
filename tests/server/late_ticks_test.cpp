// guffd's late-tick warning (server/late_ticks.h): a line when ticks were late since the last one,
// at most once per interval of ticks, with the count since the last line; the line's text.
#include "late_ticks.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <sstream>
#include <string>

namespace guff::test {
namespace {

using server::LateTickReport;

TEST(LateTicks, OneLinePerIntervalOfTicksCountingEveryLateTick) {
  LateTickReport report(600);  // 10 s at 60 Hz
  report.start(1000);          // a world loaded from a snapshot at tick 1000
  // Asked once a second (every 60 ticks). No late tick: nothing.
  EXPECT_FALSE(report.check(0, 1060));
  EXPECT_FALSE(report.check(0, 1120));
  // The first late ticks are reported at once, counted from the start.
  auto due = report.check(3, 1180);
  ASSERT_TRUE(due);
  EXPECT_EQ(due->late, 3u);
  EXPECT_EQ(due->ticks, 180u);
  EXPECT_EQ(due->total, 3u);
  // More late ticks within the next 600 ticks: no line, however many.
  uint64_t late = 3;
  for (uint64_t tick = 1240; tick < 1180 + 600; tick += 60) {
    late += 5;
    EXPECT_FALSE(report.check(late, tick)) << tick;
  }
  // 600 ticks after the line: one line with every late tick since it.
  due = report.check(late + 1, 1780);
  ASSERT_TRUE(due);
  EXPECT_EQ(due->late, late + 1 - 3);
  EXPECT_EQ(due->ticks, 600u);
  EXPECT_EQ(due->total, late + 1);
  // Ticks on time again: nothing, even after the interval.
  EXPECT_FALSE(report.check(late + 1, 2500));
  // A late tick after a quiet spell is reported at once (the interval has passed).
  due = report.check(late + 2, 2560);
  ASSERT_TRUE(due);
  EXPECT_EQ(due->late, 1u);
  EXPECT_EQ(due->ticks, 780u);
}

TEST(LateTicks, TheLineSaysWhereTheTickWent) {
  std::ostringstream out;
  server::Log log(spdlog::level::info, std::make_shared<spdlog::sinks::ostream_sink_mt>(out));
  server::log_late_ticks(log, LateTickReport::Due{7, 600, 40}, server::TickFigures{60.0, 18.25, 3.5, 20000, 12});
  const std::string text = out.str();
  EXPECT_NE(text.find("warn"), std::string::npos) << text;
  EXPECT_NE(text.find("7 late ticks in the last 10 s (40 since start): world 18.25 ms + fan-out 3.50 ms per tick of a "
                      "16.67 ms budget, 20000 characters, 12 streams"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace guff::test
