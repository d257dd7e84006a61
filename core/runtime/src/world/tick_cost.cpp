// TickCostEstimator (guff/world/tick_cost.h has the contract).
#include "guff/world/tick_cost.h"

#include <algorithm>

namespace guff::world {

TickCostEstimator::TickCostEstimator(Options options, size_t types) : options_(options) { resize(types); }

void TickCostEstimator::resize(size_t types) {
  if (types <= ns_.size()) return;
  ns_.resize(types, 0.0);
  samples_.resize(types, 0);
}

void TickCostEstimator::observe(int64_t tick_wall_ns, std::span<const TypeTickCost> costs) {
  int64_t busy = 0;
  for (const TypeTickCost& c : costs)
    if (c.characters > 0 && c.busy_ns > 0) busy += c.busy_ns;
  if (busy <= 0 || tick_wall_ns <= 0) return;
  ++ticks_;
  const size_t n = std::min(costs.size(), ns_.size());
  for (size_t t = 0; t < n; ++t) {
    const TypeTickCost& c = costs[t];
    if (c.characters == 0 || c.busy_ns <= 0) continue;
    // This type's share of the tick's wall time, per character.
    double sample = static_cast<double>(tick_wall_ns) * (static_cast<double>(c.busy_ns) / static_cast<double>(busy)) /
                    static_cast<double>(c.characters);
    uint64_t& k = samples_[t];
    double& ns = ns_[t];
    if (k < static_cast<uint64_t>(std::max(options_.warmup_ticks, 1))) {
      ns += (sample - ns) / static_cast<double>(k + 1);  // the plain mean of the first ticks
    } else {
      sample = std::min(sample, ns * options_.outlier_factor);
      ns += options_.smoothing * (sample - ns);
    }
    ++k;
  }
}

double TickCostEstimator::estimate_ns(size_t type) const {
  if (measured(type)) return ns_[type];
  double highest = 0.0;
  for (size_t t = 0; t < ns_.size(); ++t)
    if (measured(t)) highest = std::max(highest, ns_[t]);
  return highest;
}

double TickCostEstimator::predicted_ns(std::span<const size_t> counts) const {
  double total = 0.0;
  for (size_t t = 0; t < counts.size(); ++t) total += static_cast<double>(counts[t]) * estimate_ns(t);
  return total;
}

}  // namespace guff::world
