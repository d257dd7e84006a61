#include "log.h"

#include <spdlog/sinks/stdout_sinks.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

namespace guff::server {

RateLimiter::RateLimiter(size_t categories, Options options, Clock clock)
    : options_(options), clock_(std::move(clock)), buckets_(categories) {
  const double now = clock_();
  for (Bucket& b : buckets_) {
    b.tokens = options_.burst;
    b.last = now;
  }
}

bool RateLimiter::admit(size_t category) {
  const double now = clock_();
  std::lock_guard lock(mu_);
  Bucket& b = buckets_.at(category);
  if (now > b.last) {
    b.tokens = std::min(options_.burst, b.tokens + (now - b.last) * options_.per_second);
    b.last = now;
  }
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return true;
  }
  ++b.suppressed;
  return false;
}

uint64_t RateLimiter::take_suppressed(size_t category) {
  std::lock_guard lock(mu_);
  return std::exchange(buckets_.at(category).suppressed, 0);
}

std::string_view category_name(LogCategory category) {
  switch (category) {
    case LogCategory::kServer: return "server";
    case LogCategory::kStreamStart: return "stream start";
    case LogCategory::kStreamEnd: return "stream end";
    case LogCategory::kAuthFailure: return "authentication failure";
    case LogCategory::kRejected: return "rejected call";
    case LogCategory::kCount: break;
  }
  return "?";
}

Result<spdlog::level::level_enum> parse_log_level(std::string_view name) {
  static constexpr std::pair<std::string_view, spdlog::level::level_enum> kLevels[] = {
      {"trace", spdlog::level::trace}, {"debug", spdlog::level::debug}, {"info", spdlog::level::info},
      {"warn", spdlog::level::warn},   {"error", spdlog::level::err},   {"off", spdlog::level::off}};
  for (const auto& [n, level] : kLevels)
    if (n == name) return level;
  return Error{"", 0, 0, "must be trace, debug, info, warn, error or off, got '" + std::string(name) + "'"};
}

std::string printable(std::string_view text, size_t max) {
  std::string out;
  const bool cut = text.size() > max;
  if (cut) text = text.substr(0, max);
  out.reserve(text.size() + 3);
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char buf[5];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  if (cut) out += "...";
  return out;
}

double Log::steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Log::Log(spdlog::level::level_enum level, spdlog::sink_ptr sink, RateLimiter::Options limits, RateLimiter::Clock clock)
    : logger_(std::make_shared<spdlog::logger>("guffd", sink ? std::move(sink)
                                                             : std::make_shared<spdlog::sinks::stderr_sink_mt>())),
      limiter_(static_cast<size_t>(LogCategory::kCount), limits, std::move(clock)) {
  logger_->set_level(level);
  logger_->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l guffd: %v");
  // A line is written as soon as it is logged (stderr is unbuffered; a file sink is flushed).
  logger_->flush_on(spdlog::level::trace);
  for (auto& l : suppressed_level_) l.store(spdlog::level::off);
}

bool Log::admit(LogCategory category, spdlog::level::level_enum level) {
  if (limiter_.admit(static_cast<size_t>(category))) return true;
  std::atomic<int>& highest = suppressed_level_[static_cast<size_t>(category)];
  int seen = highest.load(std::memory_order_relaxed);
  // off (6) means "none yet"; otherwise keep the highest level suppressed.
  while ((seen == spdlog::level::off || seen < level) &&
         !highest.compare_exchange_weak(seen, level, std::memory_order_relaxed)) {
  }
  return false;
}

void Log::report_suppressed() {
  for (size_t c = 1; c < static_cast<size_t>(LogCategory::kCount); ++c) {
    const uint64_t n = limiter_.take_suppressed(c);
    if (n == 0) continue;
    const int level = suppressed_level_[c].exchange(spdlog::level::off, std::memory_order_relaxed);
    logger_->log(level == spdlog::level::off ? spdlog::level::info : static_cast<spdlog::level::level_enum>(level),
                 "suppressed {} similar messages ({})", n, category_name(static_cast<LogCategory>(c)));
  }
}

}  // namespace guff::server
