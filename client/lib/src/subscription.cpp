// guff/client/subscription.h: starting and stopping, the live changes, the queue's consumer side.
// The library thread's loop is in subscription_stream.cpp, the statistics in subscription_stats.cpp.
#include <cmath>
#include <string>

#include "subscription_impl.h"

namespace guff::client {
namespace {

bool valid_fps(double fps) { return std::isfinite(fps) && fps > 0.0 && fps <= kMaxStreamFps; }

bool valid_interest(const Interest& in) {
  switch (in.kind) {
    case Interest::Kind::kAll: return true;
    case Interest::Kind::kIds: return in.ids.size() <= kMaxInterestIds;
    case Interest::Kind::kSphere:
      return std::isfinite(in.centre[0]) && std::isfinite(in.centre[1]) && std::isfinite(in.centre[2]) &&
             std::isfinite(in.radius) && in.radius > 0.0f;
  }
  return false;
}

bool valid_budget(uint32_t kbps) { return kbps == 0 || (kbps >= kMinBudgetKbps && kbps <= kMaxBudgetKbps); }

bool valid_view(const View& v) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(v.eye[i]) || !std::isfinite(v.forward[i])) return false;
  return std::isfinite(v.half_angle) && v.half_angle >= 0.0f && v.half_angle <= 3.14159274f;
}

void to_proto(const View& in, guff::v1::View& out) {
  out.mutable_eye()->set_x(in.eye[0]);
  out.mutable_eye()->set_y(in.eye[1]);
  out.mutable_eye()->set_z(in.eye[2]);
  out.mutable_forward()->set_x(in.forward[0]);
  out.mutable_forward()->set_y(in.forward[1]);
  out.mutable_forward()->set_z(in.forward[2]);
  out.set_half_angle(in.half_angle);
}

Error option_error(std::string message) { return Error{"", 0, 0, std::move(message)}; }

}  // namespace

const char* state_name(SubscriptionState s) {
  switch (s) {
    case SubscriptionState::kConnecting: return "connecting";
    case SubscriptionState::kStreaming: return "streaming";
    case SubscriptionState::kBackingOff: return "backing_off";
    case SubscriptionState::kStopped: return "stopped";
  }
  return "?";
}

bool retryable(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:         // a server (or proxy) ended the stream, which guffd does not do itself
    case grpc::StatusCode::CANCELLED:  // cancelled by the other side (ours is not retried: stop())
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::ABORTED: return true;
    default: return false;
  }
}

void to_proto(const Interest& in, guff::v1::Interest& out) {
  switch (in.kind) {
    case Interest::Kind::kAll: out.set_all(true); break;
    case Interest::Kind::kIds: {
      auto* ids = out.mutable_ids()->mutable_ids();
      ids->Clear();
      for (uint32_t id : in.ids) ids->Add(id);
      break;
    }
    case Interest::Kind::kSphere: {
      auto* s = out.mutable_radius();
      s->mutable_centre()->set_x(in.centre[0]);
      s->mutable_centre()->set_y(in.centre[1]);
      s->mutable_centre()->set_z(in.centre[2]);
      s->set_radius(in.radius);
      break;
    }
  }
}

guff::v1::ClientReport full_report(const StreamSettings& s, bool compact_header) {
  guff::v1::ClientReport r;
  r.set_fps(s.fps);
  to_proto(s.interest, *r.mutable_interest());
  r.set_format(s.format);
  r.set_decodes_every_frame(true);  // the library thread resolves every frame before the queue
  r.set_compact_header(compact_header);
  r.set_max_kbps(s.max_kbps);
  if (s.view) to_proto(*s.view, *r.mutable_view());
  return r;
}

// ---- Impl: construction, stop, the queue's consumer side, live changes -----------------------------

Subscription::Impl::Impl(const Connection& connection, SubscribeOptions options, FrameCallback on_frame)
    : connection_(connection),
      options_(std::move(options)),
      on_frame_(std::move(on_frame)),
      settings_{options_.fps, options_.interest, options_.format, options_.max_kbps, options_.view},
      jitter_rng_(std::random_device{}()) {
  if (!on_frame_) queue_.resize(options_.queue_frames);
}

void Subscription::Impl::stop() {
  {
    std::lock_guard lock(mu_);
    stop_requested_ = true;
    stopping_.store(true, std::memory_order_relaxed);
    if (context_ != nullptr) context_->TryCancel();
  }
  cv_.notify_all();
  if (std::this_thread::get_id() == thread_.get_id()) return;  // from a callback: the loop ends after it
  std::lock_guard join(join_mu_);
  if (thread_.joinable()) thread_.join();
}

bool Subscription::Impl::pop_locked(guff::v1::Frame& out, FrameMeta* meta) {
  if (queue_size_ == 0) return false;
  Slot& s = queue_[queue_head_];
  out.Swap(&s.frame);  // the caller's old Frame (and its capacity) takes the slot
  if (meta != nullptr) *meta = s.meta;
  queue_head_ = (queue_head_ + 1) % queue_.size();
  --queue_size_;
  return true;
}

void Subscription::Impl::send_locked(const guff::v1::ClientReport& delta) {
  // A failed Write means the stream is ending; the next one is opened with settings_.
  if (writer_ != nullptr) (void)writer_->Write(delta);
}

void Subscription::Impl::acknowledge_state(const guff::v1::Frame& frame, const FrameMeta& meta, bool now) {
  bool state = false;
  for (const auto& c : frame.characters()) state = state || c.format() == guff::v1::POSE_STATE;
  // A frame of an earlier stream names ticks the open stream never sent: nothing to acknowledge.
  if (!state || meta.session != session_.load(std::memory_order_relaxed)) return;
  if (!now) {  // poll mode: the library thread sends it (the application's thread never writes)
    pending_state_ack_.store(frame.tick(), std::memory_order_relaxed);
    return;
  }
  std::lock_guard lock(write_mu_);
  state_ack_.set_ack_tick(frame.tick());
  send_locked(state_ack_);
}

// ---- Subscription --------------------------------------------------------------------------------

Subscription::Subscription(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Subscription::~Subscription() { stop(); }

Result<std::unique_ptr<Subscription>> Subscription::start(const Connection& connection, SubscribeOptions options,
                                                          FrameCallback on_frame) {
  if (!valid_fps(options.fps))
    return option_error("fps must be a finite number in (0, 1000], got " + std::to_string(options.fps));
  if (!valid_interest(options.interest))
    return option_error("interest: at most 4096 ids, or a sphere with a finite centre and a radius > 0");
  if (!guff::v1::PoseFormat_IsValid(options.format))
    return option_error("unknown pose format " + std::to_string(static_cast<int>(options.format)));
  if (!valid_budget(options.max_kbps))
    return option_error("max_kbps must be 0 (no budget) or in [16, 1000000], got " + std::to_string(options.max_kbps));
  if (options.view && !valid_view(*options.view))
    return option_error("view: eye and forward must be finite and half_angle in [0, pi]");
  if (!on_frame && options.queue_frames == 0) return option_error("queue_frames must be at least 1");
  const Backoff& b = options.backoff;
  if (!(std::isfinite(b.initial) && b.initial >= 0.0 && std::isfinite(b.max) && b.max >= b.initial &&
        std::isfinite(b.multiplier) && b.multiplier >= 1.0 && b.jitter >= 0.0 && b.jitter < 1.0))
    return option_error("backoff: need 0 <= initial <= max (finite), multiplier >= 1, jitter in [0, 1)");
  if (!(options.stats_window > 0.0 && options.stats_window <= 60.0))
    return option_error("stats_window must be in (0, 60] seconds");
  auto impl = std::make_unique<Impl>(connection, std::move(options), std::move(on_frame));
  Impl* raw = impl.get();
  std::unique_ptr<Subscription> s(new Subscription(std::move(impl)));
  raw->thread_ = std::thread([raw] { raw->run(); });
  return s;
}

void Subscription::stop() { impl_->stop(); }

bool Subscription::poll(guff::v1::Frame& out, FrameMeta* meta) {
  FrameMeta m;
  {
    std::lock_guard lock(impl_->mu_);
    if (!impl_->pop_locked(out, &m)) return false;
  }
  impl_->acknowledge_state(out, m, false);
  if (meta != nullptr) *meta = m;
  return true;
}

bool Subscription::wait_for(guff::v1::Frame& out, std::chrono::nanoseconds timeout, FrameMeta* meta) {
  FrameMeta m;
  {
    std::unique_lock lock(impl_->mu_);
    impl_->cv_.wait_for(lock, timeout,
                        [&] { return impl_->queue_size_ > 0 || impl_->state_ == SubscriptionState::kStopped; });
    if (!impl_->pop_locked(out, &m)) return false;
  }
  impl_->acknowledge_state(out, m, false);
  if (meta != nullptr) *meta = m;
  return true;
}

void Subscription::report_missing_baseline() {
  std::lock_guard lock(impl_->write_mu_);
  guff::v1::ClientReport r;
  r.set_missing_baseline(true);
  impl_->send_locked(r);
}

bool Subscription::wait_stopped(std::chrono::nanoseconds timeout) const {
  std::unique_lock lock(impl_->mu_);
  return impl_->cv_.wait_for(lock, timeout, [&] { return impl_->state_ == SubscriptionState::kStopped; });
}

bool Subscription::set_fps(double fps) {
  if (!valid_fps(fps)) return false;
  impl_->change(&StreamSettings::fps, fps, [fps](guff::v1::ClientReport& r) { r.set_fps(fps); });
  return true;
}

bool Subscription::set_interest(const Interest& interest) {
  if (!valid_interest(interest)) return false;
  impl_->change(&StreamSettings::interest, interest,
                [&interest](guff::v1::ClientReport& r) { to_proto(interest, *r.mutable_interest()); });
  return true;
}

bool Subscription::set_format(guff::v1::PoseFormat format) {
  if (!guff::v1::PoseFormat_IsValid(format)) return false;
  impl_->change(&StreamSettings::format, format, [format](guff::v1::ClientReport& r) { r.set_format(format); });
  return true;
}

bool Subscription::set_max_kbps(uint32_t kbps) {
  if (!valid_budget(kbps)) return false;
  impl_->change(&StreamSettings::max_kbps, kbps, [kbps](guff::v1::ClientReport& r) { r.set_max_kbps(kbps); });
  return true;
}

bool Subscription::set_view(const View& view) {
  if (!valid_view(view)) return false;
  impl_->change(&StreamSettings::view, view, [&view](guff::v1::ClientReport& r) { to_proto(view, *r.mutable_view()); });
  return true;
}

StreamSettings Subscription::settings() const {
  std::lock_guard lock(impl_->write_mu_);
  return impl_->settings_;
}

SubscriptionState Subscription::state() const {
  std::lock_guard lock(impl_->mu_);
  return impl_->state_;
}

grpc::Status Subscription::last_status() const {
  std::lock_guard lock(impl_->mu_);
  return impl_->last_status_;
}

Stats Subscription::stats() const {
  const int64_t now =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  Stats out;
  std::lock_guard lock(impl_->mu_);
  impl_->stats_.snapshot(out, now, impl_->options_.stats_window);
  out.queued = impl_->queue_size_;
  out.state = impl_->state_;
  return out;
}

}  // namespace guff::client
