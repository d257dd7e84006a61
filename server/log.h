#pragma once
// guffd's log: levelled, timestamped lines on stderr through spdlog, rate-limited per category so
// that no client can grow it without bound (500 bad Spawns log about 20 lines, then one a second,
// and a "suppressed N similar messages" line; docs/design.md "The server's tick").
//
// Thread-safety: every member is callable from any thread (gRPC reactions, the io thread).
// Lines never contain a token: callers log a client as "token #k" (auth.h) or "anonymous".

#include <spdlog/common.h>
#include <spdlog/logger.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"

namespace guff::server {

// One token bucket per category: `burst` messages at once, refilled at `per_second` up to
// `burst`. A message that finds the bucket empty is counted, not written. The clock is injected
// (seconds on any monotonic scale) so tests drive it tick by tick.
class RateLimiter {
 public:
  using Clock = std::function<double()>;
  struct Options {
    double burst = 20.0;
    double per_second = 1.0;
  };

  RateLimiter(size_t categories, Options options, Clock clock);
  // True when a message of `category` may be written now (takes a token); otherwise false and
  // the message counts as suppressed.
  bool admit(size_t category);
  // The messages of `category` suppressed since the last call, and resets the count.
  uint64_t take_suppressed(size_t category);

 private:
  struct Bucket {
    double tokens = 0.0;
    double last = 0.0;
    uint64_t suppressed = 0;
  };
  Options options_;
  Clock clock_;
  std::mutex mu_;
  std::vector<Bucket> buckets_;
};

// What a line is about; each category has a bucket of its own. kServer (start, stop, snapshot
// errors: things guffd does, not things clients make it do) is never limited.
enum class LogCategory : uint8_t { kServer, kStreamStart, kStreamEnd, kAuthFailure, kRejected, kCount };
std::string_view category_name(LogCategory category);

// trace|debug|info|warn|error|off (ServerOptions::log_level, guffd --log-level). The error's
// message ("must be trace, ..., got 'x'") is meant to follow the setting's name.
Result<spdlog::level::level_enum> parse_log_level(std::string_view name);

// A client-supplied string made safe for one log line: control characters escaped, at most
// `max` bytes kept ("..." marks a cut).
std::string printable(std::string_view text, size_t max = 200);

class Log {
 public:
  // Seconds of std::chrono::steady_clock.
  static double steady_seconds();

  // Lines go to `sink` (stderr when null) at `level` and above.
  explicit Log(spdlog::level::level_enum level, spdlog::sink_ptr sink = nullptr, RateLimiter::Options limits = {},
               RateLimiter::Clock clock = &Log::steady_seconds);

  template <class... Args>
  void write(LogCategory category, spdlog::level::level_enum level, fmt::format_string<Args...> format,
             Args&&... args) {
    if (!logger_->should_log(level)) return;  // below the level: neither written nor counted
    if (category != LogCategory::kServer && !admit(category, level)) return;
    logger_->log(level, format, std::forward<Args>(args)...);
  }

  // One "suppressed N similar messages" line for each category that suppressed some since the
  // last call. The server calls it once a second and at shutdown.
  void report_suppressed();
  void flush() { logger_->flush(); }
  spdlog::level::level_enum level() const { return logger_->level(); }

 private:
  bool admit(LogCategory category, spdlog::level::level_enum level);

  std::shared_ptr<spdlog::logger> logger_;
  RateLimiter limiter_;
  // The highest level a category suppressed since its last report (the report's own level).
  std::array<std::atomic<int>, static_cast<size_t>(LogCategory::kCount)> suppressed_level_{};
};

}  // namespace guff::server
