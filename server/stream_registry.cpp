#include "stream_registry.h"

#include <boost/asio/post.hpp>

#include "rpc_validation.h"

namespace guff::server {

namespace asio = boost::asio;

// ---- StreamReactor ---------------------------------------------------------------------------
StreamReactor::StreamReactor(StreamRegistry* registry, uint64_t number, Caller caller, std::string peer)
    : registry_(registry), number_(number), caller_(std::move(caller)), peer_(std::move(peer)) {}

void StreamReactor::begin(std::shared_ptr<StreamReactor> self) {
  self_ = std::move(self);
  StartSendInitialMetadata();
  StartRead(&report_bytes_);
}

void StreamReactor::finish(grpc::Status status) {
  std::lock_guard lock(mu_);
  finish_locked(std::move(status));
}

void StreamReactor::refresh(StreamSettings& out) {
  std::lock_guard lock(mu_);
  if (settings_version_ == refreshed_version_) return;
  refreshed_version_ = settings_version_;
  out = settings_;
}

FrameBuffer* StreamReactor::frame_for() {
  std::lock_guard lock(mu_);
  if (done_ || finishing_) return nullptr;
  // The first free buffer in array order: a stream of large frames, which never queues more than
  // one, keeps reusing (and holding the capacity of) the first three only.
  for (FrameBuffer& f : frames_)
    if (&f != in_flight_ && !is_pending_locked(&f)) return &f;
  return nullptr;  // unreachable: one in flight and kMaxPendingFrames pending leave one free
}

bool StreamReactor::is_pending_locked(const FrameBuffer* buffer) const {
  for (size_t i = 0; i < pending_count_; ++i)
    if (pending_[i] == buffer) return true;
  return false;
}

void StreamReactor::drop_oldest_pending_locked() {
  pending_bytes_ -= pending_size_[0];
  for (size_t i = 1; i < pending_count_; ++i) {
    pending_[i - 1] = pending_[i];
    pending_size_[i - 1] = pending_size_[i];
  }
  pending_[--pending_count_] = nullptr;
}

void StreamReactor::clear_pending_locked() {
  pending_.fill(nullptr);
  pending_count_ = 0;
  pending_bytes_ = 0;
}

void StreamReactor::frame_ready(FrameBuffer* frame) {
  std::lock_guard lock(mu_);
  if (done_ || finishing_) return;
  if (in_flight_ == nullptr) {
    start_write_locked(frame);
    return;
  }
  const size_t bytes = frame->frame.ByteSizeLong();
  while (pending_count_ > 0 && (pending_count_ == kMaxPendingFrames || pending_bytes_ + bytes > kMaxPendingBytes)) {
    drop_oldest_pending_locked();
    drops_.fetch_add(1, std::memory_order_relaxed);
  }
  pending_[pending_count_] = frame;
  pending_size_[pending_count_++] = bytes;
  pending_bytes_ += bytes;
}

void StreamReactor::start_write_locked(FrameBuffer* buffer) {
  in_flight_ = buffer;
  ++written_;
  // The count as this frame leaves, not as it was built: a frame that waited in the queue while an
  // older one was dropped is the first the client sees after the gap, and must already count it.
  buffer->frame.set_drops(drops_.load(std::memory_order_relaxed));
  StartWrite(&buffer->frame);
}

void StreamReactor::OnReadDone(bool ok) {
  if (!ok) {
    // The client closed its side (WritesDone) or left: the stream ends.
    finish(grpc::Status::OK);
    return;
  }
  if (!grpc::SerializationTraits<guff::v1::ClientReport>::Deserialize(&report_bytes_, &report_).ok()) {
    finish(invalid("a report does not parse as guff.v1.ClientReport (protobuf wire format)"));
    return;
  }
  StreamSettings next;
  grpc::Status s;
  {
    std::lock_guard lock(mu_);
    s = apply_report(report_, registry_->max_fps(), settings_, next);
    if (s.ok()) {
      settings_ = std::move(next);
      ++settings_version_;
    }
  }
  if (!s.ok()) {
    finish(s);
    return;
  }
  StartRead(&report_bytes_);
}

void StreamReactor::OnWriteDone(bool ok) {
  std::lock_guard lock(mu_);
  in_flight_ = nullptr;
  if (!ok) {  // the client went away or the server is cancelling the call
    clear_pending_locked();
    if (!finishing_) {
      finishing_ = true;
      final_status_ = grpc::Status::CANCELLED;
    }
    start_finish_locked();
    return;
  }
  if (finishing_) {
    start_finish_locked();
    return;
  }
  if (pending_count_ > 0) {
    FrameBuffer* next = pending_[0];
    drop_oldest_pending_locked();  // taken off the queue, not lost
    start_write_locked(next);
  }
}

void StreamReactor::finish_locked(grpc::Status status) {
  if (finishing_ || done_) return;
  finishing_ = true;
  final_status_ = std::move(status);
  clear_pending_locked();
  if (in_flight_ == nullptr) start_finish_locked();
}

void StreamReactor::start_finish_locked() {
  if (finish_started_) return;
  finish_started_ = true;
  Finish(final_status_);
}

void StreamReactor::OnDone() {
  grpc::Status status;
  uint64_t written = 0;
  {
    std::lock_guard lock(mu_);
    done_ = true;
    in_flight_ = nullptr;
    clear_pending_locked();
    status = final_status_;
    written = written_;
  }
  registry_->log().write(LogCategory::kStreamEnd, spdlog::level::info,
                         "stream {} end: status={} \"{}\" frames={} drops={}", number_, code_name(status.error_code()),
                         printable(status.error_message()), written, drops());
  registry_->done(this);
  self_.reset();  // may delete this; nothing may follow
}

grpc::ServerBidiReactor<grpc::ByteBuffer, guff::v1::Frame>* refused_stream(const grpc::Status& status) {
  struct Refused : grpc::ServerBidiReactor<grpc::ByteBuffer, guff::v1::Frame> {
    explicit Refused(const grpc::Status& s) { Finish(s); }
    void OnDone() override { delete this; }
  };
  return new Refused(status);
}

// ---- StreamRegistry --------------------------------------------------------------------------
StreamRegistry::StreamRegistry(asio::io_context& io, const std::atomic<bool>& stopping, int max_streams, double max_fps,
                               Log& log)
    : io_(io), stopping_(stopping), max_streams_(max_streams), max_fps_(max_fps), log_(log) {}

grpc::ServerBidiReactor<grpc::ByteBuffer, guff::v1::Frame>* StreamRegistry::open(grpc::CallbackServerContext* ctx,
                                                                                 Caller caller) {
  grpc::Status refused;
  if (stopping_.load()) {
    refused = grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down");
  } else if (active_.fetch_add(1) >= max_streams_) {
    active_.fetch_sub(1);
    refused = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                           "the server serves at most " + std::to_string(max_streams_) + " streams");
  }
  if (!refused.ok()) {
    log_.write(LogCategory::kRejected, spdlog::level::warn, "rejected Stream from {}: {} \"{}\"",
               printable(ctx->peer()), code_name(refused.error_code()), refused.error_message());
    return refused_stream(refused);
  }
  const uint64_t number = opened_.fetch_add(1) + 1;
  log_.write(LogCategory::kStreamStart, spdlog::level::info, "stream {} start: peer={} client={}", number,
             printable(ctx->peer()), caller.label());
  auto reactor = std::make_shared<StreamReactor>(this, number, std::move(caller), ctx->peer());
  reactor->begin(reactor);
  asio::post(io_, [this, reactor] {
    if (stopping_.load()) {
      reactor->finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
      return;
    }
    streams_.push_back(reactor);
    descs_.emplace_back();
  });
  return reactor.get();
}

void StreamRegistry::done(StreamReactor* r) {
  active_.fetch_sub(1);
  asio::post(io_, [this, r] {
    for (size_t i = 0; i < streams_.size(); ++i) {
      if (streams_[i].get() != r) continue;
      if (i + 1 != streams_.size()) {
        streams_[i] = std::move(streams_.back());
        descs_[i] = std::move(descs_.back());
      }
      streams_.pop_back();
      descs_.pop_back();
      break;
    }
  });
}

std::span<StreamDesc> StreamRegistry::refresh() {
  for (size_t i = 0; i < streams_.size(); ++i) {
    streams_[i]->refresh(descs_[i].settings);
    descs_[i].drops = streams_[i]->drops();
  }
  return descs_;
}

void StreamRegistry::finish_all(const grpc::Status& status) {
  for (const auto& s : streams_) s->finish(status);
}

}  // namespace guff::server
