// guff/client/subscription.h: the library thread — open a stream, read it, deliver or queue each
// frame, and when it ends decide between a retry after a backoff and the end (the rules are in the
// header comment).
#include <algorithm>
#include <cmath>

#include "subscription_impl.h"

namespace guff::client {
namespace {

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int64_t unix_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void Subscription::Impl::run() {
  uint64_t session = 0;
  size_t failures = 0;  // attempts in a row that delivered no frame
  for (;;) {
    grpc::Status status;
    const bool delivered = stream_once(session, status);
    failures = delivered ? 0 : failures + 1;
    const size_t limit = options_.backoff.max_retries;
    const bool retry = options_.reconnect && retryable(status.error_code()) && (limit == 0 || failures <= limit);
    const SubscriptionState next = retry ? SubscriptionState::kBackingOff : SubscriptionState::kStopped;
    // The callback runs before state() shows `next`: once wait_stopped() returns, it has run.
    if (stopping_.load()) break;
    if (options_.on_status) options_.on_status(status, next);
    {
      std::lock_guard lock(mu_);
      if (stop_requested_) break;
      state_ = next;
    }
    cv_.notify_all();
    if (!retry) break;
    const auto delay = std::chrono::duration<double>(delay_seconds(failures));
    std::unique_lock lock(mu_);
    if (cv_.wait_for(lock, delay, [&] { return stop_requested_; })) break;
  }
  {
    std::lock_guard lock(mu_);
    state_ = SubscriptionState::kStopped;
  }
  cv_.notify_all();
}

double Subscription::Impl::delay_seconds(size_t failures) {
  const Backoff& b = options_.backoff;
  // After a stream that delivered frames (failures 0) and after the first failed attempt: initial.
  const double exponent = failures == 0 ? 0.0 : static_cast<double>(failures - 1);
  const double base = std::min(b.max, b.initial * std::pow(b.multiplier, exponent));
  std::uniform_real_distribution<double> factor(1.0 - b.jitter, 1.0 + b.jitter);
  return b.jitter > 0.0 ? base * factor(jitter_rng_) : base;
}

bool Subscription::Impl::stream_once(uint64_t& session, grpc::Status& status) {
  auto context = std::make_unique<grpc::ClientContext>();
  connection_.authorize(*context);
  {
    std::lock_guard lock(mu_);
    if (stop_requested_) {
      status = grpc::Status(grpc::StatusCode::CANCELLED, "stopped");
      return false;
    }
    context_ = context.get();  // stop() may cancel it from now on, even before the call starts
    state_ = SubscriptionState::kConnecting;
    stats_.on_attempt();
  }
  cv_.notify_all();
  // A fresh channel per attempt: one whose connection broke would sit out gRPC's own reconnect
  // backoff (1 s growing to 120 s) and fail our attempts fast in the meantime.
  const std::shared_ptr<grpc::Channel> channel = connection_.new_channel();
  const std::unique_ptr<guff::v1::Guff::Stub> stub = guff::v1::Guff::NewStub(channel);
  std::unique_ptr<grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>> stream =
      stub->Stream(context.get());
  {
    std::lock_guard lock(write_mu_);
    (void)stream->Write(full_report(settings_, options_.compact_header));  // a failure shows as the stream's status
    writer_ = stream.get();
  }
  bool delivered = false;
  resolver_.reset();  // a new stream: the server holds none of the old one's baselines
  pending_state_ack_.store(0, std::memory_order_relaxed);
  for (;;) {
    resolver_.recycle(frame_);  // compact headers' positions go back to the resolver (no allocation)
    if (!stream->Read(&frame_)) break;
    FrameMeta meta;
    meta.received_steady_ns = steady_ns();
    meta.received_unix_ns = unix_ns();
    meta.wire_bytes = frame_.ByteSizeLong();
    for (const auto& c : frame_.characters()) meta.wire_pose_bytes += c.pose().size();
    // Delta records become keys before anyone sees the frame (the queue may drop frames; the
    // baselines must not miss one), and the frame is acknowledged at once.
    if (const uint64_t given = pending_state_ack_.exchange(0, std::memory_order_relaxed); given != 0) {
      std::lock_guard lock(write_mu_);  // POSE_STATE frames poll() gave out since the last Read
      state_ack_.set_ack_tick(given);
      (void)stream->Write(state_ack_);
    }
    const DeltaResolution resolved = resolver_.resolve(frame_);
    if (resolved.ack_tick != 0 || resolved.missing) {
      std::lock_guard lock(write_mu_);
      ack_.set_ack_tick(resolved.ack_tick);
      ack_.set_missing_baseline(resolved.missing);
      (void)stream->Write(ack_);  // a failure shows as the stream's status
    }
    const bool first = !delivered;
    if (first) ++session;
    delivered = true;
    meta.session = session;
    session_.store(session, std::memory_order_relaxed);
    deliver(meta, first);
  }
  {
    std::lock_guard lock(write_mu_);  // waits for a live change's Write in progress
    writer_ = nullptr;
  }
  status = stream->Finish();
  {
    std::lock_guard lock(mu_);
    context_ = nullptr;
    last_status_ = status;
    stats_.on_stream_end();
  }
  return delivered;
}

void Subscription::Impl::deliver(const FrameMeta& meta, bool first) {
  if (stopping_.load(std::memory_order_relaxed)) return;  // stop() was asked for: deliver nothing more
  if (on_frame_) {
    {
      std::lock_guard lock(mu_);
      if (first) state_ = SubscriptionState::kStreaming;
      stats_.on_frame(frame_, meta);
    }
    on_frame_(frame_, meta);
    acknowledge_state(frame_, meta, true);  // handed over: the application has seen it
    return;
  }
  {
    std::lock_guard lock(mu_);
    if (first) state_ = SubscriptionState::kStreaming;
    stats_.on_frame(frame_, meta);
    if (queue_size_ == queue_.size()) {  // full: the oldest goes (its slot is reused just below)
      queue_head_ = (queue_head_ + 1) % queue_.size();
      --queue_size_;
      stats_.on_local_drop();
    }
    Slot& s = queue_[(queue_head_ + queue_size_) % queue_.size()];
    s.frame.Swap(&frame_);  // the slot's old Frame becomes the next Read's target
    s.meta = meta;
    ++queue_size_;
  }
  cv_.notify_all();
}

}  // namespace guff::client
