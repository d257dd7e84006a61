#include "stream_registry.h"

#include <bit>
#include <boost/asio/post.hpp>
#include <cstring>

#include "rpc_validation.h"
#include "server_limits.h"

namespace guff::server {

namespace asio = boost::asio;

// ---- StreamReactor ---------------------------------------------------------------------------
StreamReactor::StreamReactor(StreamRegistry* registry, uint64_t number, Caller caller, std::string peer)
    : registry_(registry),
      number_(number),
      caller_(std::move(caller)),
      caller_label_(caller_.label()),
      peer_(std::move(peer)) {}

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

void StreamReactor::Slot::clear() {
  slices.clear();  // capacity kept
  buffer.Clear();
}

StreamReactor::Slot* StreamReactor::free_slot_locked() {
  for (Slot& f : frames_)
    if (&f != in_flight_ && !is_pending_locked(&f)) return &f;
  return nullptr;  // unreachable: one in flight and kMaxPendingFrames pending leave one free
}

bool StreamReactor::is_pending_locked(const Slot* slot) const {
  for (size_t i = 0; i < pending_count_; ++i)
    if (pending_[i] == slot) return true;
  return false;
}

void StreamReactor::drop_oldest_pending_locked() {
  pending_bytes_ -= pending_[0]->bytes;
  pending_[0]->clear();
  for (size_t i = 1; i < pending_count_; ++i) pending_[i - 1] = pending_[i];
  pending_[--pending_count_] = nullptr;
}

void StreamReactor::clear_pending_locked() {
  for (size_t i = 0; i < pending_count_; ++i) pending_[i]->clear();
  pending_.fill(nullptr);
  pending_count_ = 0;
  pending_bytes_ = 0;
}

void StreamReactor::frame_ready(const WireFrame& frame, const grpc::Slice& tick_bytes) {
  std::lock_guard lock(mu_);
  if (done_ || finishing_) return;
  if (in_flight_ != nullptr)
    while (pending_count_ > 0 &&
           (pending_count_ == kMaxPendingFrames || pending_bytes_ + frame.size > kMaxPendingBytes)) {
      drop_oldest_pending_locked();
      drops_.fetch_add(1, std::memory_order_relaxed);
    }
  Slot* slot = free_slot_locked();
  slot->slices.resize(2);  // the head's two parts, made when the write starts
  // Slice::sub, not the C grpc_slice_sub: with this gRPC (1.51) the C call on a user-data slice
  // leaks a reference (measured: the tick's bytes never came back), Slice::sub does not.
  for (size_t i = 1; i < frame.ranges.size(); ++i) {
    const ByteRange& r = frame.ranges[i];
    slot->slices.push_back(tick_bytes.sub(r.offset, r.offset + r.length));
  }
  slot->tick = frame.tick;
  slot->skipped = frame.skipped;
  slot->server_time = frame.server_time;
  slot->sampled_unix_ns = frame.sampled_unix_ns;
  slot->bytes = frame.size;
  if (in_flight_ == nullptr) {
    start_write_locked(slot);
    return;
  }
  pending_[pending_count_++] = slot;
  pending_bytes_ += frame.size;
}

void StreamReactor::start_write_locked(Slot* slot) {
  in_flight_ = slot;
  written_tick_.store(slot->tick, std::memory_order_relaxed);
  ++written_;
  // The count as this frame leaves, not as it was built: a frame that waited in the queue while an
  // older one was dropped is the first the client sees after the gap, and must already count it.
  FrameHead head;
  write_frame_head(slot->tick, slot->server_time, slot->sampled_unix_ns,
                   slot->skipped + drops_.load(std::memory_order_relaxed), head);
  slot->slices[0] = grpc::Slice(head.first, head.first_size);  // inline: at most 23 bytes
  slot->slices[1] = grpc::Slice(head.second, head.second_size);
  slot->buffer = grpc::ByteBuffer(slot->slices.data(), slot->slices.size());  // its own references
  slot->slices.clear();
  StartWrite(&slot->buffer);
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
  // Acknowledgements are not settings: they go straight to the publisher's view (refresh), and a
  // report of nothing else (the usual one, after every frame) copies no settings.
  if (report_.ack_tick() != 0) ack_tick_.store(report_.ack_tick(), std::memory_order_relaxed);
  if (report_.missing_baseline()) missing_baselines_.fetch_add(1, std::memory_order_relaxed);
  const bool only_acks = !changes_settings(report_);
  StreamSettings next;
  grpc::Status s;
  {
    std::lock_guard lock(mu_);
    if (!only_acks || settings_.fps <= 0.0) {  // (a first report must set fps: apply_report says so)
      s = apply_report(report_, registry_->max_fps(), settings_, next);
      if (s.ok()) {
        settings_ = std::move(next);
        ++settings_version_;
      }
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
  if (in_flight_ != nullptr) in_flight_->clear();  // its tick's bytes may go back to the pool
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
    Slot* next = pending_[0];
    pending_bytes_ -= next->bytes;  // taken off the queue, not lost
    for (size_t i = 1; i < pending_count_; ++i) pending_[i - 1] = pending_[i];
    pending_[--pending_count_] = nullptr;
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
    for (Slot& f : frames_) f.clear();
    status = final_status_;
    written = written_;
  }
  registry_->log().write(LogCategory::kStreamEnd, spdlog::level::info,
                         "stream {} end: status={} \"{}\" frames={} drops={}", number_, code_name(status.error_code()),
                         printable(status.error_message()), written, drops());
  registry_->done(this);
  self_.reset();  // may delete this; nothing may follow
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* refused_stream(const grpc::Status& status) {
  struct Refused : grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
    explicit Refused(const grpc::Status& s) { Finish(s); }
    void OnDone() override { delete this; }
  };
  return new Refused(status);
}

// ---- StreamRegistry --------------------------------------------------------------------------
StreamRegistry::StreamRegistry(asio::io_context& io, const std::atomic<bool>& stopping, int max_streams, double max_fps,
                               Log& log)
    : io_(io), stopping_(stopping), max_streams_(max_streams), max_fps_(max_fps), log_(log) {}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* StreamRegistry::open(grpc::CallbackServerContext* ctx,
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
    descs_[i].ack_tick = streams_[i]->ack_tick();
    descs_[i].missing_baselines = streams_[i]->missing_baselines();
    descs_[i].written_tick = streams_[i]->written_tick();
  }
  return descs_;
}

void StreamRegistry::begin(const SharedBytes& bytes) {
  bytes.ref();  // dropped by gRPC's slice when its last sub-slice goes
  tick_bytes_ =
      grpc::Slice(grpc_slice_new_with_user_data(
                      const_cast<uint8_t*>(bytes.data()), bytes.size(),
                      [](void* b) { static_cast<const SharedBytes*>(b)->unref(); }, const_cast<SharedBytes*>(&bytes)),
                  grpc::Slice::STEAL_REF);
}

void StreamRegistry::frame_ready(size_t stream, const WireFrame& frame) {
  streams_[stream]->frame_ready(frame, tick_bytes_);
}

void StreamRegistry::refuse(size_t stream, const Refusal& why) {
  streams_[stream]->finish(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, refusal_message(why)));
}

namespace {

size_t put_varint(uint64_t v, uint8_t* out) {
  size_t n = 0;
  for (; v >= 0x80; v >>= 7) out[n++] = static_cast<uint8_t>(v | 0x80);
  out[n++] = static_cast<uint8_t>(v);
  return n;
}

}  // namespace

void write_frame_head(uint64_t tick, double server_time, int64_t sampled_unix_ns, uint64_t drops, FrameHead& out) {
  static_assert(std::endian::native == std::endian::little, "fixed64 is written as the machine's bytes");
  size_t a = 0, b = 0;
  if (tick != 0) {
    out.first[a++] = 1 << 3 | 0;  // field 1, varint
    a += put_varint(tick, out.first + a);
  }
  const auto time_bits = std::bit_cast<uint64_t>(server_time);
  if (time_bits != 0) {           // protobuf leaves out +0.0 only (it compares the bits)
    out.first[a++] = 2 << 3 | 1;  // field 2, fixed64
    std::memcpy(out.first + a, &time_bits, 8);
    a += 8;
  }
  if (sampled_unix_ns != 0) {
    out.second[b++] = 3 << 3 | 0;
    b += put_varint(static_cast<uint64_t>(sampled_unix_ns), out.second + b);  // int64: two's complement
  }
  if (drops != 0) {
    out.second[b++] = 4 << 3 | 0;
    b += put_varint(drops, out.second + b);
  }
  out.first_size = a;
  out.second_size = b;
}

std::string refusal_message(const Refusal& why) {
  const std::string format = guff::v1::PoseFormat_Name(why.format);
  if (why.kind == Refusal::Kind::kTooManyVertexCharacters)
    return "this stream's interest holds " + std::to_string(why.characters) + " characters in " + format +
           "; skinned-vertex frames are limited to " + std::to_string(limits::kMaxVertexCharacters) +
           " characters per stream: narrow the interest (ids or radius) or use POSE_JOINTS_QUANTIZED";
  return "a frame of this stream would be " + std::to_string(why.bytes) + " bytes (" + std::to_string(why.characters) +
         " characters in " + format + "), over the limit of " + std::to_string(limits::kMaxFrameBytes) +
         " bytes per message: watch fewer characters (ids or radius) or use a smaller format (POSE_JOINTS_QUANTIZED, "
         "POSE_VERTICES_Q16)";
}

void StreamRegistry::finish_all(const grpc::Status& status) {
  for (const auto& s : streams_) s->finish(status);
}

}  // namespace guff::server
