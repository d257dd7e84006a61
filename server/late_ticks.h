#pragma once
// When guffd logs late ticks: the io thread asks once a second (every tick_rate ticks) with the
// late ticks since start and the world's tick count; a line is due when ticks were late since the
// last line and, after the first line, at least `interval_ticks` ticks have run since it (10 s of
// ticks by default). Counting ticks, not wall time, makes a server that falls behind log even less
// often, and makes the rule testable tick by tick (tests/server/late_ticks_test.cpp).
//
// Thread: one caller (guffd's io thread); no locking.

#include <cstdint>
#include <optional>
#include <string>

#include "log.h"

namespace guff::server {

class LateTickReport {
 public:
  explicit LateTickReport(uint64_t interval_ticks) : interval_ticks_(interval_ticks) {}
  // The world's tick when the count starts (a world loaded from a snapshot does not start at 0).
  void start(uint64_t tick) { since_tick_ = tick; }

  struct Due {
    uint64_t late;   // late ticks since the last line (or the start)
    uint64_t ticks;  // ticks run since then
    uint64_t total;  // late ticks since start
  };
  // `late_total`: late ticks since start; `tick`: the world's tick count. A line is due, or not.
  std::optional<Due> check(uint64_t late_total, uint64_t tick);

 private:
  uint64_t interval_ticks_;
  uint64_t logged_ = 0;      // late_total at the last line
  uint64_t since_tick_ = 0;  // the tick of the last line, or start()'s
  bool reported_ = false;
};

// What the io thread measured of the ticks, for the line.
struct TickFigures {
  double tick_rate;
  double world_ms, fan_out_ms;  // per tick, the last second's mean
  uint64_t characters, streams;
};
// Writes the warning: "N late ticks in the last S s (T since start): world W ms + fan-out F ms per
// tick of a B ms budget, C characters, K streams" (kServer: the LateTickReport is its limit).
void log_late_ticks(Log& log, const LateTickReport::Due& due, const TickFigures& figures);

}  // namespace guff::server
