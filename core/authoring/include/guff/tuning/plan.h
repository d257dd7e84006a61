#pragma once
// Segment plans: how many intermediate frames each keyframe pair of a sequence plays (paper
// section 3). A plan is one integer n_k >= 0 per segment k (keyframe k -> k + 1); the segment lasts
// n_k + 1 playback frames at the reference rate. The three controls combine as
//
//   real_k = S * r(x_k) * w(s_k) / sum_j r(x_j) * w(s_j)      (then bounds, then integer rounding)
//
// where r is the uniformity relation function of the normalised distance x_k, w the evolution
// weight of the segment's normalised position, S the designer's total; the timing factor scales
// the integer plan afterwards (apply_timing). docs/tuning.md derives every formula.
//
// Everything here works on plain spans and is deterministic (same input, same bytes out).

#include <climits>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace guff::tuning {

// ---- evolution (paper 3.2) ------------------------------------------------------------------

// The slow in / slow out curves. Each is a profile e(s) over s = |2u - 1| in [0, 1], where u in
// [0, 1] is the normalised position of a segment's midpoint: s = 0 in the middle of the sequence,
// 1 at both ends. e(0) = 0, e(1) = 1, e is increasing, so weights are symmetric about the middle
// and larger at the ends (more frames = slower there).
enum class Curve { kNone, kSine, kParabola, kCubic };

std::string_view curve_name(Curve c);  // "none", "sine", "parabola", "cubic"
// Parses a curve name (as curve_name prints it); false when unknown.
bool parse_curve(std::string_view name, Curve& out);

// e(s): none 0 (flat); sine (1 - cos(pi s)) / 2; parabola s^2; cubic 2 s^2 - s^3 (the cubic
// Hermite spline from (0, slope 0) to (1, slope 1)). s outside [0, 1] is clamped.
double curve_profile(Curve c, double s);
// The symmetric position of segment k of n: s = |2k + 1 - n| / n (exact for mirrored segments).
double segment_symmetric_position(int k, int n);
// The evolution weight middle + (1 - middle) * e(s); middle in (0, 1] is the weight of the middle
// relative to the ends (1: flat). kNone gives 1.
double evolution_weight(Curve c, double s, double middle);

// ---- uniformity (paper 3.1) -----------------------------------------------------------------

// d / max(d) (all zeros when every distance is 0 or the input is empty); negative or non-finite
// distances count as 0.
std::vector<double> normalize_distances(std::span<const double> distances);
// The relation function r(x) = x^exponent (exponent > 0; 1 = proportional). All-zero input gives
// all ones (a static clip has no preferred segment).
std::vector<double> relation_weights(std::span<const double> normalized, double exponent);

// ---- integer allocation ---------------------------------------------------------------------

// Integer counts proportional to `weights` with min <= n_k <= max and sum n_k == total exactly.
// The total is first clamped to [K min, K max]. Continuous shares come from water-filling (a
// segment that would leave the bounds is pinned at the bound and the rest re-shared); the
// integers from largest remainder (ties: segments nearer the ends first, then lower index, which
// keeps symmetric inputs symmetric when the remainder allows). Non-positive or non-finite weights
// count as 0; when every free weight is 0 the share is equal. min < 0 is taken as 0; max < min as min.
std::vector<int> allocate_counts(std::span<const double> weights, long long total, int min = 0, int max = INT_MAX);

// ---- timing (paper 3.3) and Doom's default --------------------------------------------------

// Scales a plan by factor F >= 0 with cumulative rounding: out_k = R(F C_{k+1}) - R(F C_k), where
// C_k = n_0 + ... + n_{k-1} and R(x) = floor(x + 1/2). Each out_k is within 1 of F n_k, the total
// is R(F sum n) exactly, and it costs O(K) without allocating (playback may call it per frame).
// out.size() must equal counts.size(). Negative counts count as 0.
void apply_timing(std::span<const int> counts, double factor, std::span<int> out);
std::vector<int> apply_timing(std::span<const int> counts, double factor);

// Doom 3 plays every keyframe pair in 1 / frameRate seconds: at fps_ref that is
// c = fps_ref / frameRate - 1 intermediate frames per segment (>= 0; 1.5 for 24 fps at 60).
double doom_default_count(int frame_rate, double fps_ref);
// The global count c realised in integers over n segments: n_k = R(c (k + 1)) - R(c k), so the
// sequence keeps Doom's wall-clock duration exactly up to one frame (24 fps: 2, 1, 2, 1, ...).
std::vector<int> doom_default_plan(int num_segments, int frame_rate, double fps_ref);
long long doom_default_total(int num_segments, int frame_rate, double fps_ref);

// Playback length of a plan in playback frames: sum (n_k + 1).
long long playback_length(std::span<const int> counts);
// The keyframe position (as SampleJob takes it) of a playback frame p in [0, L]: p in segment k
// (S_k <= p <= S_k + n_k + 1, S_k = sum_{j<k} (n_j + 1)) maps to k + (p - S_k) / (n_k + 1).
// p < 0 gives 0 and p > L the last keyframe. O(K).
double keyframe_position(std::span<const int> counts, double playback_frame);

// ---- plans ------------------------------------------------------------------------------------

struct PlanRequest {
  bool uniformity = true;  // weight segments by keyframe distance (else equal weights)
  double exponent = 1.0;   // relation function exponent (> 0)
  Curve evolution = Curve::kNone;
  double middle = 0.25;  // evolution weight of the middle relative to the ends, (0, 1]
  long long total = -1;  // requested sum of counts before timing; < 0: Doom's default total
  int min_frames = 0;    // per-segment bounds before timing
  int max_frames = INT_MAX;
};

// The plan for a sequence whose segment distances are given (one per segment). frame_rate and
// fps_ref only matter for the default total.
std::vector<int> make_plan(std::span<const double> distances, const PlanRequest& request, int frame_rate,
                           double fps_ref);

// One row of `guff tune analyze`: the segment from keyframe `from` to `to` and its counts.
struct SegmentRow {
  int from = 0, to = 1;
  double distance = 0.0, normalized = 0.0;
  int doom = 0;                           // Doom's default
  int uniformity = 0;                     // uniformity alone
  int sine = 0, parabola = 0, cubic = 0;  // uniformity combined with each evolution curve
  int combined = 0;                       // uniformity + the requested evolution curve, timing applied
};

struct SegmentTable {
  std::vector<SegmentRow> rows;
  long long total = 0;           // the total each plan sums to (before timing)
  long long combined_total = 0;  // after timing
};

// The whole table. request.evolution picks the curve of `combined` (kNone: uniformity only);
// request.uniformity = false gives equal weights in every column but doom.
SegmentTable analyze_segments(std::span<const double> distances, const PlanRequest& request, double timing,
                              int frame_rate, double fps_ref);

}  // namespace guff::tuning
