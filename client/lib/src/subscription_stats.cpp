// guff/client/subscription.h: the statistics (StatsRecorder, subscription_impl.h). Fixed rings, no
// allocation per frame or per snapshot.
#include <algorithm>
#include <cmath>

#include "subscription_impl.h"

namespace guff::client {

void StatsRecorder::on_frame(const guff::v1::Frame& frame, const FrameMeta& meta) {
  if (frames_ == 0) first_steady_ns_ = meta.received_steady_ns;
  ++frames_;
  bytes_ += meta.wire_bytes;
  session_ = meta.session;
  drops_current_ = frame.drops();
  stream_fps_ = frame.fps();
  latency_ns_[latency_next_] = meta.received_unix_ns - frame.sampled_unix_ns();
  latency_next_ = (latency_next_ + 1) % kLatencySamples;
  latency_count_ = std::min(latency_count_ + 1, kLatencySamples);
  arrivals_[arrival_next_] = {meta.received_steady_ns, meta.wire_bytes};
  arrival_next_ = (arrival_next_ + 1) % kRateSamples;
  arrival_count_ = std::min(arrival_count_ + 1, kRateSamples);
}

void StatsRecorder::on_stream_end() {
  drops_ended_ += drops_current_;  // the next stream counts its drops from 0
  drops_current_ = 0;
}

void StatsRecorder::snapshot(Stats& out, int64_t now_steady_ns, double window_seconds) const {
  out.frames = frames_;
  out.bytes = bytes_;
  out.server_drops = drops_ended_ + drops_current_;
  out.local_drops = local_drops_;
  out.attempts = attempts_;
  out.session = session_;
  out.reconnects = session_ > 0 ? session_ - 1 : 0;
  out.stream_fps = stream_fps_;

  // Rates. Walk back from the newest arrival over those inside the window.
  const auto window_ns = static_cast<int64_t>(window_seconds * 1e9);
  const int64_t from = now_steady_ns - window_ns;
  size_t n = 0;
  uint64_t bytes = 0;
  int64_t oldest = 0, newest = 0;
  for (size_t k = 0; k < arrival_count_; ++k) {
    const Arrival& a = arrivals_[(arrival_next_ + kRateSamples - 1 - k) % kRateSamples];
    if (a.steady_ns < from) break;
    if (k == 0) newest = a.steady_ns;
    oldest = a.steady_ns;
    ++n;
    bytes += a.bytes;
  }
  out.fps = out.bytes_per_second = out.window_seconds = 0.0;
  if (frames_ > 0 && now_steady_ns - first_steady_ns_ >= window_ns && !(n == kRateSamples && oldest > from)) {
    // A full window: what arrived in it over its length.
    out.window_seconds = window_seconds;
  } else if (n >= 2) {
    // The first window (or a ring that holds less than the window): the frames' own rate, n - 1
    // intervals from the oldest to the newest, whose bytes are those of the n - 1 later frames.
    out.window_seconds = static_cast<double>(newest - oldest) * 1e-9;
    const Arrival& first = arrivals_[(arrival_next_ + kRateSamples - n) % kRateSamples];
    bytes -= first.bytes;
    --n;
  }
  if (out.window_seconds > 0.0) {
    out.fps = static_cast<double>(n) / out.window_seconds;
    out.bytes_per_second = static_cast<double>(bytes) / out.window_seconds;
  }

  // Latency percentiles: nearest rank over a sorted copy of the ring (on the stack).
  std::array<int64_t, kLatencySamples> sorted;
  const size_t m = latency_count_;
  std::copy_n(latency_ns_.begin(), m, sorted.begin());  // the ring's first m entries are its live ones
  std::sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(m));
  const auto rank = [&](double p) {
    const auto r = static_cast<size_t>(std::ceil(p * static_cast<double>(m)));
    return static_cast<double>(sorted[std::clamp<size_t>(r, 1, m) - 1]) * 1e-6;
  };
  out.latency = {};
  out.latency.samples = m;
  if (m > 0) {
    out.latency.p50_ms = rank(0.50);
    out.latency.p90_ms = rank(0.90);
    out.latency.p99_ms = rank(0.99);
    out.latency.max_ms = static_cast<double>(sorted[m - 1]) * 1e-6;
  }
}

}  // namespace guff::client
