#include "late_ticks.h"

namespace guff::server {

std::optional<LateTickReport::Due> LateTickReport::check(uint64_t late_total, uint64_t tick) {
  if (late_total == logged_) return std::nullopt;
  if (reported_ && tick - since_tick_ < interval_ticks_) return std::nullopt;
  const Due due{late_total - logged_, tick - since_tick_, late_total};
  logged_ = late_total;
  since_tick_ = tick;
  reported_ = true;
  return due;
}

void log_late_ticks(Log& log, const LateTickReport::Due& due, const TickFigures& f) {
  log.write(LogCategory::kServer, spdlog::level::warn,
            "{} late ticks in the last {:.0f} s ({} since start): world {:.2f} ms + fan-out {:.2f} ms per tick of a "
            "{:.2f} ms budget, {} characters, {} streams",
            due.late, static_cast<double>(due.ticks) / f.tick_rate, due.total, f.world_ms, f.fan_out_ms,
            1000.0 / f.tick_rate, f.characters, f.streams);
}

}  // namespace guff::server
