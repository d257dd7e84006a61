#pragma once
// A single updating progress line on stderr for long commands (load, record, replay --realtime,
// big inspect and tune runs), e.g. "record: 12.3 s, 369 frames (30.0/s), 17.7 s left".
//
// Shown only to a person: when stderr is a terminal and --json was not given (a script reading
// JSON, or stderr captured to a file or pipe, sees no progress text). The line is redrawn at most
// every 0.25 s of the injected clock (the first update draws at once) and erased by finish() or the
// destructor. Not thread-safe: one thread updates it.
#include <cstdio>
#include <functional>
#include <string>

namespace guff::cli {

// Whether a progress line is wanted: on a terminal, without --json.
bool progress_wanted(bool stderr_is_tty, bool json);
// isatty(STDERR_FILENO).
bool stderr_is_tty();

class Progress {
 public:
  using Clock = std::function<double()>;     // seconds, monotonic
  static constexpr double kInterval = 0.25;  // seconds between redraws (~4 per second)

  // `label` leads the line ("record"), `unit` names what is counted ("frames"). Disabled: every
  // call does nothing. Defaults: the steady clock and stderr.
  Progress(std::string label, std::string unit, bool enabled, Clock clock = {}, std::FILE* out = stderr);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // What "left" is estimated from (0: not known): a time limit in seconds from construction, a
  // count to reach, or (per update) the fraction done.
  void set_time_limit(double seconds) { time_limit_ = seconds; }
  void set_count_limit(double count) { count_limit_ = count; }

  // `count` done so far; `fraction` in [0, 1] when known (< 0: not known). Draws when due.
  void update(double count, double fraction = -1.0);
  // Erases the line (when one is shown), e.g. before printing to the same terminal; the next update
  // that is due draws it again.
  void clear();
  // Erases the line for good.
  void finish();

  bool enabled() const { return enabled_; }
  int draws() const { return draws_; }

  // The line's text (no "\r"): "<label>: <elapsed> s, <count> <unit> (<rate>/s)[, <left> s left]".
  // `left` < 0: not shown.
  static std::string format(const std::string& label, double elapsed, double count, const std::string& unit,
                            double left);
  // The time left estimated from the limits (the soonest), or -1 when none is known.
  static double estimate_left(double elapsed, double count, double time_limit, double count_limit, double fraction);

 private:
  std::string label_, unit_;
  bool enabled_;
  Clock clock_;
  std::FILE* out_;
  double start_ = 0.0, last_draw_ = 0.0;
  double time_limit_ = 0.0, count_limit_ = 0.0;
  bool shown_ = false, finished_ = false;
  int draws_ = 0;
};

}  // namespace guff::cli
