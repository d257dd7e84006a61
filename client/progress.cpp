// client/progress.h.
#include "progress.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>

namespace guff::cli {

bool progress_wanted(bool stderr_is_tty_now, bool json) { return stderr_is_tty_now && !json; }

bool stderr_is_tty() { return isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::string label, std::string unit, bool enabled, Clock clock, std::FILE* out)
    : label_(std::move(label)), unit_(std::move(unit)), enabled_(enabled), clock_(std::move(clock)), out_(out) {
  if (!clock_)
    clock_ = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  start_ = clock_();
}

Progress::~Progress() { finish(); }

std::string Progress::format(const std::string& label, double elapsed, double count, const std::string& unit,
                             double left) {
  const double rate = elapsed > 0.0 ? count / elapsed : 0.0;
  char buf[256];
  int n =
      std::snprintf(buf, sizeof buf, "%s: %.1f s, %.0f %s (%.1f/s)", label.c_str(), elapsed, count, unit.c_str(), rate);
  if (left >= 0.0 && n > 0 && static_cast<size_t>(n) < sizeof buf)
    std::snprintf(buf + n, sizeof buf - static_cast<size_t>(n), ", %.1f s left", left);
  return buf;
}

double Progress::estimate_left(double elapsed, double count, double time_limit, double count_limit, double fraction) {
  double left = -1.0;
  const auto take = [&left](double v) { left = left < 0.0 ? v : std::min(left, v); };
  if (time_limit > 0.0) take(std::max(0.0, time_limit - elapsed));
  if (count_limit > 0.0 && count > 0.0 && elapsed > 0.0) take(std::max(0.0, count_limit - count) * elapsed / count);
  if (fraction > 0.0 && elapsed > 0.0) take(std::max(0.0, elapsed * (1.0 - std::min(fraction, 1.0)) / fraction));
  return left;
}

void Progress::update(double count, double fraction) {
  if (!enabled_ || finished_) return;
  const double now = clock_();
  if (draws_ > 0 && now - last_draw_ < kInterval) return;
  last_draw_ = now;
  const double elapsed = now - start_;
  const std::string line =
      format(label_, elapsed, count, unit_, estimate_left(elapsed, count, time_limit_, count_limit_, fraction));
  std::fprintf(out_, "\r%s\x1b[K", line.c_str());
  std::fflush(out_);
  shown_ = true;
  ++draws_;
}

void Progress::clear() {
  if (!shown_) return;
  std::fputs("\r\x1b[K", out_);
  std::fflush(out_);
  shown_ = false;  // redrawn by the next update that is due (still at most ~4 per second)
}

void Progress::finish() {
  clear();
  finished_ = true;
}

}  // namespace guff::cli
