#include "guff/tuning/transitions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <tuple>

#include "guff/tuning/plan.h"

namespace guff::tuning {

std::string_view warning_name(WarningKind k) {
  switch (k) {
    case WarningKind::kRubber: return "rubber";
    case WarningKind::kJump: return "jump";
    case WarningKind::kDisplaceAndBack: return "displace_and_back";
    case WarningKind::kHitAndBack: return "hit_and_back";
  }
  return "rubber";
}

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}
std::string num(long long v) { return std::to_string(v); }
std::string quoted(const std::string& s) { return "\"" + s + "\""; }

// A sequence's shape at a playback frame, as the two keyframes around it and the mix between them
// (vertices are lerped: close enough to the joint-space interpolation for a threshold test).
struct ShapeAt {
  std::span<const Vec3> a, b;
  Vec3 centroid_a, centroid_b;
  float t = 0.0f;
};

struct Timeline {
  const SequenceSpec* seq = nullptr;
  long long length = 0;

  double wrap(double p, bool cycles) const {
    if (cycles && length > 0) {
      p = std::fmod(p, static_cast<double>(length));
      if (p < 0.0) p += static_cast<double>(length);
      return p;
    }
    return std::clamp(p, 0.0, static_cast<double>(length));
  }
  ShapeAt shape_at(double p, bool cycles) const {
    const KeyframeShapes& s = *seq->shapes;
    const double kp = keyframe_position(seq->segments, wrap(p, cycles));
    int k = static_cast<int>(std::floor(kp));
    k = std::clamp(k, 0, std::max(s.num_frames - 1, 0));
    const int k1 = std::min(k + 1, s.num_frames - 1);
    return ShapeAt{s.frame(k), s.frame(k1), s.centroids[size_t(k)], s.centroids[size_t(k1)],
                   static_cast<float>(std::clamp(kp - static_cast<double>(k), 0.0, 1.0))};
  }
};

constexpr size_t kRubberPoints = 1024;

double shape_difference(const ShapeAt& x, const ShapeAt& y) {
  const size_t n = std::min(x.a.size(), y.a.size());
  if (n == 0) return 0.0;
  const Vec3 cx = glm::mix(x.centroid_a, x.centroid_b, x.t);
  const Vec3 cy = glm::mix(y.centroid_a, y.centroid_b, y.t);
  const Vec3 shift = cx - cy;
  // The mean is estimated on evenly strided points (at most ~kRubberPoints): the analysis tries
  // every start frame of every non-deterministic blend, and the estimate of a mean over thousands
  // of vertices moves little.
  const size_t stride = std::max<size_t>(1, n / kRubberPoints);
  double sum = 0.0;
  size_t count = 0;
  for (size_t i = 0; i < n; i += stride, ++count) {
    const Vec3 px = glm::mix(x.a[i], x.b[i], x.t);
    const Vec3 py = glm::mix(y.a[i], y.b[i], y.t);
    sum += static_cast<double>(glm::length(px - py - shift));
  }
  return sum / static_cast<double>(count);
}

// The worst aligned-frame difference of a blend starting at p0 (interior frames 1..B-1 only: at
// j = 0 and j = B one side has weight 0 and nothing is mixed).
struct BlendDifference {
  double worst = 0.0;
  long long at = 0;  // j of the worst frame
};

BlendDifference blend_difference(const Timeline& cur, const Timeline& fol, const TransitionSpec& t, double p0) {
  BlendDifference r;
  for (long long j = 1; j < t.blend_frames; ++j) {
    const double d = shape_difference(cur.shape_at(p0 + static_cast<double>(j), t.current_cycles),
                                      fol.shape_at(static_cast<double>(j), t.following_cycles));
    if (d > r.worst) {
      r.worst = d;
      r.at = j;
    }
  }
  return r;
}

// Start frames to try in [lo, hi]: every one, or an even spread of at most `cap`.
std::vector<long long> start_samples(long long lo, long long hi, long long cap) {
  std::vector<long long> out;
  if (hi < lo) return out;
  const long long span = hi - lo;
  const long long step = std::max<long long>(1, (span + cap - 1) / cap);
  for (long long p = lo; p <= hi; p += step) out.push_back(p);
  if (out.back() != hi) out.push_back(hi);
  return out;
}

Warning base(WarningKind kind, const TransitionSpec& t, const SequenceSpec& cur, const SequenceSpec& fol,
             std::string side) {
  Warning w;
  w.kind = kind;
  w.transition = t.index;
  w.current = cur.name;
  w.following = fol.name;
  w.side = std::move(side);
  return w;
}

std::string label(const TransitionSpec& t) { return "transitions[" + std::to_string(t.index) + "]"; }

void rubber(const Timeline& cur, const Timeline& fol, const TransitionSpec& t, const AnalysisOptions& o,
            std::vector<Warning>& out) {
  if (o.rubber_threshold <= 0.0 || t.blend_frames < 2 || cur.seq->shapes == nullptr || fol.seq->shapes == nullptr ||
      cur.seq->shapes->num_frames == 0 || fol.seq->shapes->num_frames == 0 ||
      cur.seq->shapes->num_points != fol.seq->shapes->num_points)
    return;
  const std::string lbl = label(t);
  if (t.deterministic) {
    const BlendDifference d = blend_difference(cur, fol, t, static_cast<double>(t.start_frame));
    if (d.worst <= o.rubber_threshold) return;
    Warning w = base(WarningKind::kRubber, t, *cur.seq, *fol.seq, "current");
    w.current_frame = t.start_frame + d.at;
    w.following_frame = d.at;
    w.value = d.worst;
    w.threshold = o.rubber_threshold;
    w.message = lbl + " rubber: " + quoted(cur.seq->name) + " frame " + num(w.current_frame) + " and " +
                quoted(fol.seq->name) + " frame " + num(w.following_frame) + " differ by " + num(d.worst) +
                " (mean vertex distance, threshold " + num(o.rubber_threshold) + ")";
    // The start frame that keeps the blend most alike, among those that also avoid the jump.
    const long long hi = std::max<long long>(0, cur.length - t.blend_frames);
    double best = d.worst;
    long long best_p = t.start_frame;
    for (long long p : start_samples(0, hi, 512)) {
      const BlendDifference e = blend_difference(cur, fol, t, static_cast<double>(p));
      if (e.worst < best) {
        best = e.worst;
        best_p = p;
      }
    }
    if (best <= o.rubber_threshold)
      w.fix = "set start_frame to " + num(best_p) + " (worst difference there " + num(best) + ")";
    else
      w.fix = "play a following sequence whose poses are closer to " + quoted(cur.seq->name) +
              "'s (the best start frame, " + num(best_p) + ", still differs by " + num(best) + ")";
    out.push_back(std::move(w));
    return;
  }
  // Non-deterministic: the event may come at any frame, so every start frame counts.
  const auto starts = start_samples(0, cur.length, 128);
  double worst = 0.0;
  long long worst_p = 0, worst_j = 0;
  size_t bad = 0;
  for (long long p : starts) {
    const BlendDifference d = blend_difference(cur, fol, t, static_cast<double>(p));
    if (d.worst > o.rubber_threshold) ++bad;
    if (d.worst > worst) {
      worst = d.worst;
      worst_p = p;
      worst_j = d.at;
    }
  }
  if (worst <= o.rubber_threshold) return;
  Warning w = base(WarningKind::kRubber, t, *cur.seq, *fol.seq, "current");
  w.current_frame = worst_p + worst_j;
  w.following_frame = worst_j;
  w.value = worst;
  w.threshold = o.rubber_threshold;
  w.message = lbl + " rubber: when the event comes at " + quoted(cur.seq->name) + " frame " + num(worst_p) +
              ", its frame " + num(w.current_frame) + " and " + quoted(fol.seq->name) + " frame " + num(worst_j) +
              " differ by " + num(worst) + " (threshold " + num(o.rubber_threshold) + "; " +
              num(100.0 * static_cast<double>(bad) / static_cast<double>(starts.size())) +
              "% of start frames exceed it)";
  w.fix = "play a following sequence whose first " + num(t.blend_frames) + " frames are closer to " +
          quoted(cur.seq->name) + "'s poses, or shorten blend_frames";
  out.push_back(std::move(w));
}

void ends_during_blend(const Timeline& cur, const Timeline& fol, const TransitionSpec& t, const AnalysisOptions& o,
                       std::vector<Warning>& out) {
  const std::string lbl = label(t);
  const long long B = t.blend_frames, L = cur.length;
  const std::string a = quoted(cur.seq->name);
  if (B > 0 && t.deterministic) {
    const long long over = t.start_frame + B - L;
    if (over > 0) {
      const std::string where = a + " ends at its frame " + num(L) + ", " + num(over) +
                                " frames before the blend (frames " + num(t.start_frame) + ".." +
                                num(t.start_frame + B) + ") does";
      std::string fix = L >= B ? "set start_frame to at most " + num(L - B)
                               : "shorten blend_frames to at most " + num(std::max<long long>(L - t.start_frame, 0)) +
                                     " or make " + a + " longer";
      Warning w =
          base(t.current_cycles ? WarningKind::kDisplaceAndBack : WarningKind::kJump, t, *cur.seq, *fol.seq, "current");
      w.current_frame = L;
      w.following_frame = L - t.start_frame;
      w.value = static_cast<double>(over);
      w.threshold = 0.0;
      if (t.current_cycles) {
        w.message = lbl + " displace-and-back: " + where +
                    " and it may cycle, so it wraps to frame 0 and the "
                    "positioning jumps and comes back";
        w.fix = "set current_cycles to false and " + fix;
      } else {
        w.message = lbl + " jump: " + where + " and it may not cycle, so the blend jumps";
        w.fix = fix;
      }
      out.push_back(std::move(w));
    }
  } else if (B > 0) {
    // The event comes at a frame p0 in 0..L; the current ends inside the blend when p0 > L - B.
    const double risk = static_cast<double>(std::min(B, L + 1)) / static_cast<double>(L + 1);
    const long long safe_blend = static_cast<long long>(std::floor(o.max_jump_risk * static_cast<double>(L + 1)));
    if (t.current_cycles) {
      Warning w = base(WarningKind::kDisplaceAndBack, t, *cur.seq, *fol.seq, "current");
      w.current_frame = L;
      w.following_frame = 1;
      w.value = risk;
      w.threshold = 0.0;
      w.message = lbl + " displace-and-back: " + a +
                  " may cycle during the blend; when the event comes in its "
                  "last " +
                  num(std::min(B, L + 1)) + " frames (" + num(100.0 * risk) +
                  "% of them) it wraps to frame 0 and the positioning jumps and comes back";
      w.fix = "set current_cycles to false";
      if (risk > o.max_jump_risk)
        w.fix += " and shorten blend_frames to at most " + num(safe_blend) + " (or make " + a + " longer)";
      out.push_back(std::move(w));
    } else if (risk > o.max_jump_risk) {
      Warning w = base(WarningKind::kJump, t, *cur.seq, *fol.seq, "current");
      w.current_frame = L;
      w.following_frame = 1;
      w.value = risk;
      w.threshold = o.max_jump_risk;
      w.message = lbl + " jump: " + a + " (" + num(L) + " frames) ends before the " + num(B) +
                  "-frame blend does when the event comes in its last " + num(std::min(B, L + 1)) + " frames (" +
                  num(100.0 * risk) + "% of start frames, more than " + num(100.0 * o.max_jump_risk) + "%)";
      w.fix = "shorten blend_frames to at most " + num(safe_blend) + " or make " + a + " longer (timing)";
      out.push_back(std::move(w));
    }
  }
  // The following sequence must last the whole blend too.
  const long long Lf = fol.length;
  if (B > Lf) {
    const std::string f = quoted(fol.seq->name);
    Warning w = base(t.following_cycles ? WarningKind::kDisplaceAndBack : WarningKind::kJump, t, *cur.seq, *fol.seq,
                     "following");
    w.current_frame = t.deterministic ? t.start_frame + Lf : Lf;
    w.following_frame = Lf;
    w.value = static_cast<double>(B - Lf);
    w.threshold = 0.0;
    const std::string where =
        f + " ends at its frame " + num(Lf) + ", " + num(B - Lf) + " frames before the " + num(B) + "-frame blend does";
    if (t.following_cycles) {
      w.message = lbl + " displace-and-back: " + where +
                  " and it may cycle, so it wraps and the positioning "
                  "jumps and comes back";
      w.fix = "set following_cycles to false and shorten blend_frames to at most " + num(Lf);
    } else {
      w.message = lbl + " jump: " + where + ", so the blend ends on a held frame";
      w.fix = "shorten blend_frames to at most " + num(Lf) + " or play a longer following sequence";
    }
    out.push_back(std::move(w));
  }
}

}  // namespace

std::vector<Warning> analyze_transitions(std::span<const SequenceSpec> sequences,
                                         std::span<const TransitionSpec> transitions, const AnalysisOptions& options) {
  std::vector<Warning> out;
  const auto valid = [&](const TransitionSpec& t) {
    return t.current >= 0 && t.following >= 0 && size_t(t.current) < sequences.size() &&
           size_t(t.following) < sequences.size();
  };
  std::vector<Timeline> lines(sequences.size());
  // A sequence's last keyframe sits at L = sum (n_k + 1); one keyframe gives L = 0.
  for (size_t i = 0; i < sequences.size(); ++i)
    lines[i] = Timeline{&sequences[i], playback_length(sequences[i].segments)};

  std::set<std::tuple<int, int, int>> seen_hits;
  for (const TransitionSpec& t : transitions) {
    if (!valid(t)) continue;
    const Timeline& cur = lines[size_t(t.current)];
    const Timeline& fol = lines[size_t(t.following)];
    rubber(cur, fol, t, options, out);
    ends_during_blend(cur, fol, t, options, out);
    if (!t.deterministic) continue;
    // Hit and back: this blend out of `current` cannot start while a blend into it still runs.
    for (const TransitionSpec& into : transitions) {
      if (!valid(into) || into.index == t.index || into.following != t.current) continue;
      if (t.start_frame >= into.blend_frames) continue;
      if (!seen_hits.insert({t.index, t.current, into.index}).second) continue;
      Warning w = base(WarningKind::kHitAndBack, t, *cur.seq, *fol.seq, "current");
      w.other_transition = into.index;
      w.current_frame = t.start_frame;
      w.following_frame = 0;
      w.value = static_cast<double>(t.start_frame);
      w.threshold = static_cast<double>(into.blend_frames);
      const std::string a = quoted(cur.seq->name);
      w.message = label(t) + " hit-and-back: it starts at " + a + " frame " + num(t.start_frame) +
                  ", while transitions[" + std::to_string(into.index) + "] into " + a +
                  " is still blending (until frame " + num(into.blend_frames) + "), so " + a +
                  " must cycle once more first";
      const long long latest = cur.length - t.blend_frames;
      if (latest >= into.blend_frames)
        w.fix = "set start_frame between " + num(into.blend_frames) + " and " + num(latest) +
                ", or shorten transitions[" + std::to_string(into.index) + "].blend_frames to at most " +
                num(t.start_frame);
      else
        w.fix = "make " + a + " longer: it must hold both blends (" + num(into.blend_frames) + " + " +
                num(t.blend_frames) + " frames) and has " + num(cur.length);
      out.push_back(std::move(w));
    }
  }
  return out;
}

}  // namespace guff::tuning
