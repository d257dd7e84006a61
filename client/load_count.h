#pragma once
// `guff load --count-only`: load clients that count frames instead of decoding them, so that on a
// shared machine the load generator is not what limits the figures. Each is a Stream of its own
// (a channel of its own, gRPC's callback API) whose frames are read as bytes; only the Frame's
// top-level fields are scanned (tick, sampled_unix_ns, drops; the characters counted by their
// tags, their bytes skipped), so no CharacterFrame is parsed and nothing is allocated per frame
// after warm-up (the scan's buffer is reused).
//
// Threads: start() and stop() from one thread; the reactions run on gRPC's threads; figures()
// after stop().

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "guff/client/connection.h"
#include "guff/v1/guff.pb.h"

namespace guff::cli {

// What a Frame's top level says, scanned from its wire bytes (protobuf's encoding, guff.proto).
struct FrameScan {
  uint64_t tick = 0;
  int64_t sampled_unix_ns = 0;
  uint64_t drops = 0;
  uint32_t characters = 0;
};
// False when `bytes` is not a well-formed Frame at its top level (a truncated field, a bad tag).
bool scan_frame(const uint8_t* bytes, size_t size, FrameScan& out);

class CountingStream final : public grpc::ClientBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  // What the stream saw while `measuring` was set (latency: receipt - Frame.sampled_unix_ns, ms).
  struct Figures {
    std::vector<double> latencies;
    uint64_t bytes = 0, character_frames = 0;
    uint64_t drops_before = 0, drops_now = 0;
    bool counted = false;
    uint64_t malformed = 0;  // frames that did not scan
  };

  // `measuring`: whether a frame now falls in the measured window; `frames`: counts those frames
  // (shared by the load's streams, for its progress line).
  CountingStream(const client::Connection& c, const guff::v1::ClientReport& report, const std::atomic<bool>& measuring,
                 std::atomic<uint64_t>& frames);
  void start();
  // Cancels the stream and waits for its end; the status it ended with (CANCELLED: ours).
  grpc::Status stop();
  const Figures& figures() const { return figures_; }

 private:
  void OnReadDone(bool ok) override;
  void OnWriteDone(bool) override {}
  void OnDone(const grpc::Status& status) override;

  std::shared_ptr<grpc::Channel> channel_;
  grpc::GenericStub stub_;
  grpc::ClientContext ctx_;
  grpc::ByteBuffer report_, frame_;
  const std::atomic<bool>& measuring_;
  std::atomic<uint64_t>& frames_;
  std::vector<grpc::Slice> slices_;  // reused
  std::string flat_;                 // reused: a frame's bytes when they span slices
  Figures figures_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  grpc::Status status_;
};

}  // namespace guff::cli
