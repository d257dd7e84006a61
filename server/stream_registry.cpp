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
  for (FrameBuffer& f : frames_)
    if (&f != in_flight_ && &f != pending_) return &f;
  return nullptr;  // unreachable: three buffers, at most two taken
}

void StreamReactor::frame_ready(FrameBuffer* frame) {
  std::lock_guard lock(mu_);
  if (done_ || finishing_) return;
  if (in_flight_ == nullptr) {
    start_write_locked(frame);
  } else {
    if (pending_ != nullptr) drops_.fetch_add(1, std::memory_order_relaxed);
    pending_ = frame;
  }
}

void StreamReactor::start_write_locked(FrameBuffer* buffer) {
  in_flight_ = buffer;
  ++written_;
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
    pending_ = nullptr;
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
  if (pending_ != nullptr) start_write_locked(std::exchange(pending_, nullptr));
}

void StreamReactor::finish_locked(grpc::Status status) {
  if (finishing_ || done_) return;
  finishing_ = true;
  final_status_ = std::move(status);
  pending_ = nullptr;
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
    in_flight_ = pending_ = nullptr;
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
