#pragma once
// The world's binary snapshot for clients, off the io thread (docs/network.md "Snapshot downloads").
//
// GetSnapshot(include_binary) and DownloadSnapshot both go through a SnapshotEncoder. On the io
// thread (which owns the World) a call takes one of a few slots — at most one per client and
// limits::kMaxSnapshotDownloads in all, else RESOURCE_EXHAUSTED saying which — and copies the
// world into the slot's storage kept from its last use (World::copy_snapshot: array copies, no
// encoding; the io thread's only cost). The encoder's own thread encodes the copy
// (World::encode_snapshot) and its CRC-32C and hands the bytes to the call, which keeps the slot
// until it ends: GetSnapshot puts them in its reply, DownloadSnapshot writes them chunk by chunk
// with one write in flight, so a slow reader is sent at its own pace and costs the slot, no more.
// A slot held longer than the configured time (ServerOptions::snapshot_download_seconds) is
// cancelled by the encoder thread (the client sees CANCELLED), so a reader that stops reading
// cannot keep a slot. Memory: each slot keeps its copy's storage for the next call; the encoded
// bytes are freed when the call ends.
//
// Both calls also take a token of SnapshotRateLimit (per client), the same bucket for both.
//
// Threads: take() and the rate limit are the io thread's; encode() may be called from it;
// release() from any thread; the `done` callbacks run on the encoder thread. stop() (any thread
// but the encoder's) ends the thread after the current encode and answers the queued ones with
// null (the server is stopping).

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "guff/v1/guff.grpc.pb.h"
#include "guff/world/world.h"
#include "log.h"

namespace guff::server {

// A token bucket per client (limits::kBinarySnapshotBurst, refilled at
// limits::kBinarySnapshotsPerSecond). io thread only. Clients are Caller labels: one per
// configured token, and "anonymous" for all callers of an open server, so the map is bounded.
class SnapshotRateLimit {
 public:
  // OK, taking a token, or RESOURCE_EXHAUSTED naming the limit and what to do.
  grpc::Status take(const std::string& client, std::chrono::steady_clock::time_point now);
  // Gives back the token take() took (the call was refused for another reason: no slot).
  void refund(const std::string& client);

 private:
  struct Bucket {
    double tokens = 0.0;
    std::chrono::steady_clock::time_point last{};
  };
  std::unordered_map<std::string, Bucket> buckets_;
};

class SnapshotEncoder {
 public:
  struct Encoded {
    std::span<const uint8_t> bytes;  // valid until release(slot)
    uint32_t crc32c = 0;
    uint64_t tick = 0;
    double time = 0.0;
  };
  // Encoder thread: the encoding, or null when the server stopped first.
  using Done = std::function<void(const Encoded*)>;

  // `slots` calls at once; a call holding its slot longer than `max_seconds` is cancelled.
  SnapshotEncoder(size_t slots, double max_seconds, Log& log);
  ~SnapshotEncoder();  // stop()
  SnapshotEncoder(const SnapshotEncoder&) = delete;
  SnapshotEncoder& operator=(const SnapshotEncoder&) = delete;

  // io thread: a free slot for `client` with `world` copied into it, or RESOURCE_EXHAUSTED (the
  // client already has one, or all are taken). `cancel` (may be empty) is called once, on the
  // encoder thread, if the slot is still held after max_seconds.
  grpc::Status take(const world::World& world, const std::string& client, std::function<void()> cancel, size_t* slot);
  // Encodes the slot's copy on the encoder thread and calls `done` there with the bytes.
  void encode(size_t slot, Done done);
  // Any thread: the call using `slot` has ended; its bytes are freed and the slot is free.
  void release(size_t slot);
  void stop();

 private:
  struct Slot {
    bool busy = false;
    std::string client;
    std::shared_ptr<world::World::SnapshotCopy> copy;  // kept from one use to the next
    std::vector<uint8_t> bytes;
    std::function<void()> cancel;
    std::chrono::steady_clock::time_point deadline{};
  };
  struct Job {
    size_t slot;
    Done done;
  };
  void run();

  const double max_seconds_;
  Log& log_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Slot> slots_;  // under mu_ (a slot's copy and bytes: its holder's, see take/encode)
  std::vector<Job> jobs_;    // under mu_
  bool stopping_ = false;    // under mu_
  std::thread thread_;
};

// What a download works with; all outlive every call (the service owns them).
struct DownloadParts {
  boost::asio::io_context& io;
  const std::atomic<bool>& stopping;
  const world::World& world;  // io thread
  SnapshotRateLimit& rate;    // io thread
  SnapshotEncoder& encoder;
  Log& log;
};

// DownloadSnapshot's reactor, for a request already authenticated and checked: admits the call
// on the io thread (rate limit, a slot), then streams the snapshot in `chunk_bytes` chunks.
// Deletes itself when done. `client` is the caller's label, `peer` its address (logs).
grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* start_download(grpc::CallbackServerContext* ctx,
                                                                  const DownloadParts& parts, std::string client,
                                                                  uint32_t chunk_bytes);

}  // namespace guff::server
