#pragma once
// The inside of guff::client::Subscription (guff/client/subscription.h): the library thread's loop
// (subscription_stream.cpp), the live changes and the queue (subscription.cpp), the statistics
// (subscription_stats.cpp).
//
// Locks: write_mu_ guards the settings and the open stream's writer, and is held across a Write (a
// Write is short: reports are small and the server always reads them); mu_ guards everything else
// and is never held across a gRPC call, so stop() and poll() never wait for the network. When both
// are taken, write_mu_ comes first.

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>

#include "guff/client/delta.h"
#include "guff/client/subscription.h"
#include "guff/v1/guff.grpc.pb.h"

namespace guff::client {

// The counters behind Stats; every member is touched under Subscription::Impl::mu_.
class StatsRecorder {
 public:
  // One frame received (before it is delivered or queued).
  void on_frame(const guff::v1::Frame& frame, const FrameMeta& meta);
  // A stream ended: its last Frame.drops becomes part of the total.
  void on_stream_end();
  void on_attempt() { ++attempts_; }
  void on_local_drop() { ++local_drops_; }
  // Fills everything but state and queued; no allocation. `now_steady_ns` ends the rate window.
  void snapshot(Stats& out, int64_t now_steady_ns, double window_seconds) const;

 private:
  struct Arrival {
    int64_t steady_ns = 0;
    size_t bytes = 0;
  };
  uint64_t frames_ = 0, bytes_ = 0, attempts_ = 0, local_drops_ = 0, session_ = 0;
  uint64_t drops_ended_ = 0;    // Frame.drops at the end of each earlier stream, summed
  uint64_t drops_current_ = 0;  // the current stream's last Frame.drops
  double stream_fps_ = 0.0;
  int64_t first_steady_ns_ = 0;
  std::array<int64_t, kLatencySamples> latency_ns_{};  // a ring: the last frames' latencies
  size_t latency_count_ = 0, latency_next_ = 0;
  std::array<Arrival, kRateSamples> arrivals_{};  // a ring: the last frames' arrival times and sizes
  size_t arrival_count_ = 0, arrival_next_ = 0;
};

class Subscription::Impl {
 public:
  Impl(const Connection& connection, SubscribeOptions options, FrameCallback on_frame);

  void run();  // the library thread
  void stop();

  bool pop_locked(guff::v1::Frame& out, FrameMeta* meta);  // under mu_
  void send_locked(const guff::v1::ClientReport& delta);   // under write_mu_: to the open stream, if any
  // One setting changed (under no lock): stored, and sent as a report that carries only it, made
  // by `fill` (every other field absent: unchanged). A value equal to the current one sends nothing.
  template <class T, class V, class Fill>
  void change(T StreamSettings::*field, const V& value, Fill fill) {
    std::lock_guard lock(write_mu_);
    if (settings_.*field == value) return;
    settings_.*field = value;
    guff::v1::ClientReport delta;
    fill(delta);
    send_locked(delta);
  }
  // Under no lock: acknowledges a POSE_STATE frame handed over (of the current session): at once
  // (`now`, the library thread) or by the library thread after its next Read (poll mode).
  void acknowledge_state(const guff::v1::Frame& frame, const FrameMeta& meta, bool now);

  // Fixed at start.
  const Connection connection_;
  const SubscribeOptions options_;
  const FrameCallback on_frame_;

  // Under write_mu_.
  std::mutex write_mu_;
  StreamSettings settings_;
  grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>* writer_ = nullptr;

  // Under mu_.
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;  // a frame queued, the state changed, stop requested
  bool stop_requested_ = false;
  grpc::ClientContext* context_ = nullptr;  // the open stream's (for TryCancel)
  SubscriptionState state_ = SubscriptionState::kConnecting;
  grpc::Status last_status_;
  StatsRecorder stats_;
  struct Slot {
    guff::v1::Frame frame;
    FrameMeta meta;
  };
  std::vector<Slot> queue_;  // poll mode: a ring of queue_frames slots, allocated once
  size_t queue_head_ = 0, queue_size_ = 0;

  // The library thread's own.
  std::atomic<bool> stopping_{false};           // stop_requested_, readable without the lock per frame
  std::atomic<uint64_t> session_{0};            // the open stream's session (FrameMeta::session), for acknowledgements
  guff::v1::ClientReport state_ack_;            // under write_mu_
  std::atomic<uint64_t> pending_state_ack_{0};  // poll mode: the newest frame given out, not yet acknowledged
  guff::v1::Frame frame_;                       // Read's target, recycled through the queue by swaps
  DeltaResolver resolver_;                      // the current stream's delta baselines (reset per stream)
  guff::v1::ClientReport ack_;                  // the acknowledgement sent after each resolved frame
  std::minstd_rand jitter_rng_;
  std::thread thread_;
  std::mutex join_mu_;

 private:
  // One stream from open to Finish; whether it delivered a frame. `status` receives its end.
  bool stream_once(uint64_t& session, grpc::Status& status);
  void deliver(const FrameMeta& meta, bool first);
  double delay_seconds(size_t failures);
};

// The full report of `s` (fps, interest, format all set).
guff::v1::ClientReport full_report(const StreamSettings& s, bool compact_header);
void to_proto(const Interest& in, guff::v1::Interest& out);

}  // namespace guff::client
