#pragma once
// Periodic snapshots (guffd --snapshot-every) written off the tick thread.
//
// The io thread (which owns the World) takes World::copy_snapshot() between two ticks — the only
// part that stalls ticking: array copies into storage kept from the last snapshot, no encoding —
// and hands the copy to submit() (and does not touch it again until idle()). The
// writer's own thread encodes it (World::encode_snapshot: the canonical bytes with their
// checksums) and replaces the file atomically (guff/base/atomic_file.h), so a crash at any moment
// leaves the last complete snapshot. One snapshot at a time: a submit() while the previous one is
// still being written is refused (the io thread skips that round and counts it).
//
// Threads: submit(), stop() and the figures are the io thread's; the writer thread only encodes,
// writes and logs.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "guff/world/world.h"
#include "log.h"

namespace guff::server {

class SnapshotWriter {
 public:
  SnapshotWriter(std::string path, Log& log);
  ~SnapshotWriter();  // stop()
  SnapshotWriter(const SnapshotWriter&) = delete;
  SnapshotWriter& operator=(const SnapshotWriter&) = delete;

  // io thread: writes `copy` (of world tick `tick`, taken in `copy_ms` on the io thread) in the
  // background; false, doing nothing, while the previous one is still being written.
  bool submit(std::shared_ptr<const world::World::SnapshotCopy> copy, uint64_t tick, double copy_ms);
  // io thread: waits for the snapshot being written (if any), then ends the thread. Idempotent.
  void stop();

  // io thread: whether a submit() now would be taken (nothing is being written).
  bool idle();
  uint64_t written() const { return written_.load(std::memory_order_relaxed); }
  uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }

 private:
  void run();

  const std::string path_;
  Log& log_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::shared_ptr<const world::World::SnapshotCopy> pending_;  // under mu_
  uint64_t tick_ = 0;
  double copy_ms_ = 0.0;
  bool busy_ = false, stopping_ = false;  // under mu_
  std::atomic<uint64_t> written_{0}, failed_{0};
  std::vector<uint8_t> bytes_;  // the writer thread's, reused from one snapshot to the next
  std::thread thread_;
};

}  // namespace guff::server
