#include "guff/tuning/plan.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace guff::tuning {
namespace {

double rounded(double x) { return std::floor(x + 0.5); }

bool usable(double w) { return std::isfinite(w) && w > 0.0; }

}  // namespace

std::string_view curve_name(Curve c) {
  switch (c) {
    case Curve::kNone: return "none";
    case Curve::kSine: return "sine";
    case Curve::kParabola: return "parabola";
    case Curve::kCubic: return "cubic";
  }
  return "none";
}

bool parse_curve(std::string_view name, Curve& out) {
  for (Curve c : {Curve::kNone, Curve::kSine, Curve::kParabola, Curve::kCubic}) {
    if (curve_name(c) == name) {
      out = c;
      return true;
    }
  }
  return false;
}

double curve_profile(Curve c, double s) {
  s = std::clamp(std::isfinite(s) ? s : 0.0, 0.0, 1.0);
  switch (c) {
    case Curve::kNone: return 0.0;
    case Curve::kSine: return 0.5 * (1.0 - std::cos(std::numbers::pi * s));
    case Curve::kParabola: return s * s;
    case Curve::kCubic: return s * s * (2.0 - s);
  }
  return 0.0;
}

double segment_symmetric_position(int k, int n) {
  if (n <= 0) return 0.0;
  // Integer arithmetic first, so segments k and n - 1 - k get bit-identical positions.
  return static_cast<double>(std::abs(2 * k + 1 - n)) / static_cast<double>(n);
}

double evolution_weight(Curve c, double s, double middle) {
  if (c == Curve::kNone) return 1.0;
  if (!(middle > 0.0)) middle = 1e-3;
  middle = std::min(middle, 1.0);
  return middle + (1.0 - middle) * curve_profile(c, s);
}

std::vector<double> normalize_distances(std::span<const double> distances) {
  std::vector<double> out(distances.size(), 0.0);
  double top = 0.0;
  for (double d : distances)
    if (usable(d)) top = std::max(top, d);
  if (top <= 0.0) return out;
  for (size_t k = 0; k < distances.size(); ++k) out[k] = usable(distances[k]) ? distances[k] / top : 0.0;
  return out;
}

std::vector<double> relation_weights(std::span<const double> normalized, double exponent) {
  if (!(exponent > 0.0) || !std::isfinite(exponent)) exponent = 1.0;
  std::vector<double> out(normalized.size(), 0.0);
  bool any = false;
  for (size_t k = 0; k < normalized.size(); ++k) {
    const double x = usable(normalized[k]) ? normalized[k] : 0.0;
    out[k] = exponent == 1.0 ? x : std::pow(x, exponent);
    any = any || out[k] > 0.0;
  }
  if (!any) std::fill(out.begin(), out.end(), 1.0);
  return out;
}

std::vector<int> allocate_counts(std::span<const double> weights, long long total, int min, int max) {
  const size_t n = weights.size();
  std::vector<int> out(n, 0);
  if (n == 0) return out;
  min = std::max(min, 0);
  max = std::max(max, min);
  const long long count = static_cast<long long>(n);
  // K * max may overflow for max = INT_MAX only beyond 2^32 segments; clamp in double to be safe.
  const double hi = static_cast<double>(count) * static_cast<double>(max);
  total = std::max(total, count * min);
  if (static_cast<double>(total) > hi) total = static_cast<long long>(hi);

  // Water-filling: share what is left among the free segments, pin the ones that leave the bounds.
  std::vector<double> real(n, 0.0);
  std::vector<char> pinned(n, 0);
  for (size_t round = 0; round <= n; ++round) {
    double left = static_cast<double>(total);
    double weight = 0.0;
    size_t free_count = 0;
    for (size_t k = 0; k < n; ++k) {
      if (pinned[k]) {
        left -= real[k];
      } else {
        ++free_count;
        if (usable(weights[k])) weight += weights[k];
      }
    }
    if (free_count == 0) break;
    for (size_t k = 0; k < n; ++k) {
      if (pinned[k]) continue;
      real[k] = weight > 0.0 ? left * (usable(weights[k]) ? weights[k] : 0.0) / weight
                             : left / static_cast<double>(free_count);
    }
    // Pin the overflows first: lowering them frees frames for the others, which may lift the
    // underflows back in bounds without pinning them.
    bool changed = false;
    for (size_t k = 0; k < n; ++k)
      if (!pinned[k] && real[k] > static_cast<double>(max)) {
        real[k] = static_cast<double>(max);
        pinned[k] = 1;
        changed = true;
      }
    if (!changed)
      for (size_t k = 0; k < n; ++k)
        if (!pinned[k] && real[k] < static_cast<double>(min)) {
          real[k] = static_cast<double>(min);
          pinned[k] = 1;
          changed = true;
        }
    if (!changed) break;
  }

  // Largest remainder.
  long long sum = 0;
  std::vector<double> frac(n, 0.0);
  for (size_t k = 0; k < n; ++k) {
    const double r = std::clamp(real[k], static_cast<double>(min), static_cast<double>(max));
    const double f = std::floor(r);
    out[k] = static_cast<int>(f);
    frac[k] = r - f;
    sum += out[k];
  }
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  const double centre = 0.5 * static_cast<double>(n - 1);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (frac[a] != frac[b]) return frac[a] > frac[b];
    const double da = std::fabs(static_cast<double>(a) - centre), db = std::fabs(static_cast<double>(b) - centre);
    if (da != db) return da > db;
    return a < b;
  });
  // Usually one pass; more only when the water-filling's shares were off by whole frames (rounding).
  while (sum < total) {
    bool gave = false;
    for (size_t i = 0; i < n && sum < total; ++i)
      if (out[order[i]] < max) {
        ++out[order[i]];
        ++sum;
        gave = true;
      }
    if (!gave) break;
  }
  while (sum > total) {
    bool took = false;
    for (size_t i = n; i-- > 0 && sum > total;)
      if (out[order[i]] > min) {
        --out[order[i]];
        --sum;
        took = true;
      }
    if (!took) break;
  }
  return out;
}

void apply_timing(std::span<const int> counts, double factor, std::span<int> out) {
  if (!(factor >= 0.0) || !std::isfinite(factor)) factor = 1.0;
  long long cumulative = 0;
  double previous = 0.0;
  for (size_t k = 0; k < counts.size() && k < out.size(); ++k) {
    cumulative += std::max(counts[k], 0);
    const double next = rounded(factor * static_cast<double>(cumulative));
    out[k] = static_cast<int>(next - previous);
    previous = next;
  }
}

std::vector<int> apply_timing(std::span<const int> counts, double factor) {
  std::vector<int> out(counts.size(), 0);
  apply_timing(counts, factor, out);
  return out;
}

double doom_default_count(int frame_rate, double fps_ref) {
  if (frame_rate <= 0 || !(fps_ref > 0.0) || !std::isfinite(fps_ref)) return 0.0;
  return std::max(0.0, fps_ref / static_cast<double>(frame_rate) - 1.0);
}

std::vector<int> doom_default_plan(int num_segments, int frame_rate, double fps_ref) {
  const double c = doom_default_count(frame_rate, fps_ref);
  std::vector<int> out(static_cast<size_t>(std::max(num_segments, 0)), 0);
  for (size_t k = 0; k < out.size(); ++k)
    out[k] = static_cast<int>(rounded(c * static_cast<double>(k + 1)) - rounded(c * static_cast<double>(k)));
  return out;
}

long long doom_default_total(int num_segments, int frame_rate, double fps_ref) {
  return static_cast<long long>(
      rounded(doom_default_count(frame_rate, fps_ref) * static_cast<double>(std::max(num_segments, 0))));
}

long long playback_length(std::span<const int> counts) {
  long long n = 0;
  for (int c : counts) n += static_cast<long long>(std::max(c, 0)) + 1;
  return n;
}

double keyframe_position(std::span<const int> counts, double playback_frame) {
  if (!(playback_frame > 0.0)) return 0.0;
  double start = 0.0;
  for (size_t k = 0; k < counts.size(); ++k) {
    const double len = static_cast<double>(std::max(counts[k], 0)) + 1.0;
    if (playback_frame <= start + len) return static_cast<double>(k) + (playback_frame - start) / len;
    start += len;
  }
  return static_cast<double>(counts.size());
}

namespace {

std::vector<double> plan_weights(std::span<const double> distances, const PlanRequest& request, Curve curve) {
  const size_t n = distances.size();
  std::vector<double> w(n, 1.0);
  if (request.uniformity) w = relation_weights(normalize_distances(distances), request.exponent);
  const int count = static_cast<int>(n);
  for (int k = 0; k < count; ++k)
    w[size_t(k)] *= evolution_weight(curve, segment_symmetric_position(k, count), request.middle);
  return w;
}

long long plan_total(const PlanRequest& request, size_t segments, int frame_rate, double fps_ref) {
  return request.total >= 0 ? request.total : doom_default_total(static_cast<int>(segments), frame_rate, fps_ref);
}

}  // namespace

std::vector<int> make_plan(std::span<const double> distances, const PlanRequest& request, int frame_rate,
                           double fps_ref) {
  const auto w = plan_weights(distances, request, request.evolution);
  return allocate_counts(w, plan_total(request, distances.size(), frame_rate, fps_ref), request.min_frames,
                         request.max_frames);
}

SegmentTable analyze_segments(std::span<const double> distances, const PlanRequest& request, double timing,
                              int frame_rate, double fps_ref) {
  SegmentTable table;
  const size_t n = distances.size();
  table.total = plan_total(request, n, frame_rate, fps_ref);
  const auto normalized = normalize_distances(distances);
  const auto doom = doom_default_plan(static_cast<int>(n), frame_rate, fps_ref);
  const auto plan_for = [&](Curve c) {
    return allocate_counts(plan_weights(distances, request, c), table.total, request.min_frames, request.max_frames);
  };
  const auto uniform = plan_for(Curve::kNone);
  const auto sine = plan_for(Curve::kSine);
  const auto parabola = plan_for(Curve::kParabola);
  const auto cubic = plan_for(Curve::kCubic);
  const auto chosen = plan_for(request.evolution);
  const auto combined = apply_timing(chosen, timing);
  table.rows.resize(n);
  for (size_t k = 0; k < n; ++k) {
    SegmentRow& r = table.rows[k];
    r.from = static_cast<int>(k);
    r.to = static_cast<int>(k) + 1;
    r.distance = distances[k];
    r.normalized = normalized[k];
    r.doom = doom[k];
    r.uniformity = uniform[k];
    r.sine = sine[k];
    r.parabola = parabola[k];
    r.cubic = cubic[k];
    r.combined = combined[k];
    table.combined_total += combined[k];
  }
  return table;
}

}  // namespace guff::tuning
