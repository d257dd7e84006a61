#pragma once
// What a character costs per tick, measured: the World times each tick (wall clock) and, per
// character type, the time its update tasks took (summed over the threads), and TickCostEstimator
// turns those measurements into a running estimate of the wall time one character of each type
// adds to a tick. A server admits a spawn only when the estimate says the world stays within its
// share of the tick budget (guffd: --tick-budget-share; docs/network.md "Admission").
//
// Why the wall time is apportioned by busy time: the budget is wall time (the next tick is due
// 1 / tick rate after this one), and with several threads a character's busy time is not its
// share of the wall time; the tick's wall time split in proportion to each type's busy time is,
// and it includes what a tick costs besides the updates (commands, waking the threads), so small
// worlds are estimated high rather than low.
//
// Contract: plain values, no threads, no allocation after construction (observe() runs every
// tick). The World owns one and updates it at the end of tick(); readers (the owner) see the
// estimate of the ticks so far.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace guff::world {

// One type's share of one tick.
struct TypeTickCost {
  uint32_t characters = 0;  // characters of the type updated in the tick
  int64_t busy_ns = 0;      // time its update tasks took, summed over the threads
};

class TickCostEstimator {
 public:
  struct Options {
    // Weight of each new tick in the running mean (an exponential moving average: about
    // 1 / smoothing ticks of memory).
    double smoothing = 0.05;
    // A tick's per-character figure is capped at this multiple of the estimate before it is
    // averaged in, once the estimate has warmed up: one tick the machine preempted (tens of
    // milliseconds) must not move the estimate by more than a few ticks' worth.
    double outlier_factor = 4.0;
    // Ticks of a type averaged plainly (mean of the first N) before the moving average starts.
    int warmup_ticks = 8;
  };

  explicit TickCostEstimator(size_t types = 0) : TickCostEstimator(Options{}, types) {}
  TickCostEstimator(Options options, size_t types);

  // Grows to `types` types (a World's add_type; not on the tick path).
  void resize(size_t types);
  size_t types() const { return ns_.size(); }

  // One tick: its wall time and each type's busy time (costs.size() == types()). Types with no
  // characters, and ticks with no busy time at all, teach nothing and change nothing.
  void observe(int64_t tick_wall_ns, std::span<const TypeTickCost> costs);

  // Wall nanoseconds one character of `type` adds to a tick; 0 while the type was never measured.
  double per_character_ns(size_t type) const { return type < ns_.size() ? ns_[type] : 0.0; }
  bool measured(size_t type) const { return type < samples_.size() && samples_[type] > 0; }
  // The estimate for `type`, or, when it was never measured, the highest of the measured types
  // (a cautious stand-in); 0 when no type was measured yet.
  double estimate_ns(size_t type) const;
  // Wall nanoseconds per tick the estimate predicts for `counts[t]` characters of each type t.
  double predicted_ns(std::span<const size_t> counts) const;
  // Ticks observed (with busy time).
  uint64_t ticks() const { return ticks_; }

 private:
  Options options_;
  std::vector<double> ns_;         // per type: wall ns per character per tick
  std::vector<uint64_t> samples_;  // per type: ticks measured
  uint64_t ticks_ = 0;
};

}  // namespace guff::world
