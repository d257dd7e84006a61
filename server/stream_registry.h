#pragma once
// The live Stream calls: admission (max_streams), each stream's settings (its checked reports),
// its frames (one write in flight and a short queue of pending frames: at most kMaxPendingFrames,
// and beyond the first at most kMaxPendingBytes in all; when full the oldest pending frame is
// dropped and counted, so the newest always goes out next) and drop counts. The queue rides out a
// write that completes late (gRPC's threads starved for a few frame intervals on a loaded machine)
// without a drop; a reader that stays slow loses frames, and a stream of large frames (skinned
// vertices) still holds at most three: in flight, one pending, one being built.
//
// Threads: a StreamReactor's gRPC callbacks run on gRPC's threads and share its state with the
// io thread under the reactor's mutex. The registry's list is the io thread's: add/remove are
// posted there; refresh(), finish_all() and the FrameSink calls (made by the Publisher on the
// pool during a publish() the io thread runs) happen there.

#include <grpcpp/grpcpp.h>

#include <array>
#include <atomic>
#include <boost/asio/io_context.hpp>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "auth.h"
#include "guff/v1/guff.grpc.pb.h"
#include "log.h"
#include "publisher.h"

namespace guff::server {

class StreamRegistry;

// One Stream call. gRPC owns it until OnDone; `self_` keeps it alive until then and the
// registry holds another reference, so the io thread never touches a deleted reactor.
class StreamReactor : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  static constexpr size_t kMaxPendingFrames = 3;
  static constexpr size_t kMaxPendingBytes = 256 * 1024;

  StreamReactor(StreamRegistry* registry, uint64_t number, Caller caller, std::string peer);

  void begin(std::shared_ptr<StreamReactor> self);
  // Any thread: ends the stream with `status` once the write in flight (if any) completes.
  void finish(grpc::Status status);

  // io thread: copies the settings into `out` when they changed since the last call (the copy
  // reuses out's storage); the frames dropped so far.
  void refresh(StreamSettings& out);
  uint64_t drops() const { return drops_.load(std::memory_order_relaxed); }
  // Delta formats: the newest tick the client acknowledged, and how many times it reported a
  // missing baseline (ClientReport.ack_tick, missing_baseline).
  uint64_t ack_tick() const { return ack_tick_.load(std::memory_order_relaxed); }
  uint64_t missing_baselines() const { return missing_baselines_.load(std::memory_order_relaxed); }
  // The tick of the last frame whose write started (the client gets it before any later frame).
  uint64_t written_tick() const { return written_tick_.load(std::memory_order_relaxed); }

  // Pool thread (FrameSink, one call per publish): the frame (its body: sub-slices of `tick_bytes`,
  // the tick's shared bytes, for every range but the head) written now or queued (a full queue
  // drops its oldest frame and counts it). The head is written when the frame's write starts,
  // with Frame.drops = frame.skipped + the drops counted by then: the queue drops its oldest
  // frame, so every loss counted then is older than this frame and every older one is counted.
  void frame_ready(const WireFrame& frame, const grpc::Slice& tick_bytes);
  uint64_t number() const { return number_; }
  const std::string& client() const { return caller_label_; }

 private:
  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnDone() override;
  void OnCancel() override {}

  void finish_locked(grpc::Status status);
  void start_finish_locked();
  // One frame held by the stream: its head's fields and its body, then the write's ByteBuffer.
  struct Slot {
    std::vector<grpc::Slice> slices;  // [0], [1]: the head (made when the write starts); the body
    uint64_t tick = 0, skipped = 0;
    double server_time = 0.0;
    int64_t sampled_unix_ns = 0;
    size_t bytes = 0;
    grpc::ByteBuffer buffer;  // the write's (gRPC needs it alive until the write is done)
    void clear();
  };
  void start_write_locked(Slot* slot);
  bool is_pending_locked(const Slot* slot) const;
  Slot* free_slot_locked();
  void drop_oldest_pending_locked();
  void clear_pending_locked();

  StreamRegistry* registry_;
  const uint64_t number_;  // for the log
  const Caller caller_;
  const std::string caller_label_;
  const std::string peer_;
  // Only the read chain touches these (one read in flight). Reports arrive as bytes and are
  // parsed here, so one that does not parse ends the stream INVALID_ARGUMENT (strict_parsing.h).
  grpc::ByteBuffer report_bytes_;
  guff::v1::ClientReport report_;
  std::shared_ptr<StreamReactor> self_;

  std::mutex mu_;
  StreamSettings settings_;
  uint64_t settings_version_ = 0, refreshed_version_ = 0;
  // Frames hold references to their ticks' shared bytes: a slot is cleared once written or
  // dropped, so an old tick's bytes go back to the publisher's pool promptly.
  std::array<Slot, kMaxPendingFrames + 2> frames_;  // alive until OnDone, as gRPC requires
  Slot* in_flight_ = nullptr;
  std::array<Slot*, kMaxPendingFrames> pending_{};  // oldest first
  size_t pending_count_ = 0;
  size_t pending_bytes_ = 0;
  bool finishing_ = false;
  bool finish_started_ = false;
  bool done_ = false;
  grpc::Status final_status_;
  uint64_t written_ = 0;
  std::atomic<uint64_t> drops_{0};
  std::atomic<uint64_t> ack_tick_{0};
  std::atomic<uint64_t> missing_baselines_{0};
  std::atomic<uint64_t> written_tick_{0};
};

// A Stream reactor that only finishes with `status` (gRPC still needs one to deliver it).
grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* refused_stream(const grpc::Status& status);

class StreamRegistry final : public FrameSink {
 public:
  StreamRegistry(boost::asio::io_context& io, const std::atomic<bool>& stopping, int max_streams, double max_fps,
                 Log& log);

  // gRPC thread (Service::Stream, after authentication): a new stream, or a reactor that only
  // finishes with RESOURCE_EXHAUSTED / UNAVAILABLE.
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* open(grpc::CallbackServerContext* ctx, Caller caller);

  // io thread: the publisher's view of every stream (settings copied when changed, drops).
  std::span<StreamDesc> refresh();
  // io thread: ends every stream with `status`.
  void finish_all(const grpc::Status& status);
  size_t size() const { return streams_.size(); }  // io thread

  // FrameSink (the indices are refresh()'s). begin wraps the tick's bytes in one gRPC slice
  // (holding a reference until the last frame made of it is written); frame_ready makes the
  // stream's ByteBuffer of sub-slices of it (reference counts, no copy); refuse ends the stream
  // RESOURCE_EXHAUSTED saying what to change.
  void begin(const SharedBytes& bytes) override;
  void frame_ready(size_t stream, const WireFrame& frame) override;
  void refuse(size_t stream, const Refusal& why) override;
  const std::vector<std::shared_ptr<StreamReactor>>& reactors() const { return streams_; }  // io thread

  double max_fps() const { return max_fps_; }
  Log& log() { return log_; }

 private:
  friend class StreamReactor;
  void done(StreamReactor* reactor);  // gRPC thread (OnDone)

  boost::asio::io_context& io_;
  const std::atomic<bool>& stopping_;
  const int max_streams_;
  const double max_fps_;
  Log& log_;
  std::atomic<int> active_{0};
  std::atomic<uint64_t> opened_{0};
  // io thread: streams_[i] is described by descs_[i].
  std::vector<std::shared_ptr<StreamReactor>> streams_;
  std::vector<StreamDesc> descs_;
  grpc::Slice tick_bytes_;  // the current publish()'s SharedBytes
};

// A Frame's head (fields 1-4: tick, server_time, sampled_unix_ns, drops) in protobuf's encoding
// (fields in number order, zero values left out), in two parts of at most 23 bytes each (tick and
// server_time; sampled_unix_ns and drops) so that each fits a gRPC slice inline (no allocation).
struct FrameHead {
  uint8_t first[23], second[23];
  size_t first_size = 0, second_size = 0;
};
void write_frame_head(uint64_t tick, double server_time, int64_t sampled_unix_ns, uint64_t drops, FrameHead& out);

// The RESOURCE_EXHAUSTED message for a refused stream (docs/network.md quotes them).
std::string refusal_message(const Refusal& why);

}  // namespace guff::server
