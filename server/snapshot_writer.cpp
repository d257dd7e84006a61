#include "snapshot_writer.h"

#include <chrono>

#include "guff/base/atomic_file.h"

namespace guff::server {

SnapshotWriter::SnapshotWriter(std::string path, Log& log)
    : path_(std::move(path)), log_(log), thread_([this] { run(); }) {}

SnapshotWriter::~SnapshotWriter() { stop(); }

bool SnapshotWriter::submit(std::shared_ptr<const world::World::SnapshotCopy> copy, uint64_t tick, double copy_ms) {
  {
    std::lock_guard lock(mu_);
    if (busy_ || stopping_) return false;
    busy_ = true;
    pending_ = std::move(copy);
    tick_ = tick;
    copy_ms_ = copy_ms;
  }
  cv_.notify_all();
  return true;
}

bool SnapshotWriter::idle() {
  std::lock_guard lock(mu_);
  return !busy_ && !stopping_;
}

void SnapshotWriter::stop() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SnapshotWriter::run() {
  std::unique_lock lock(mu_);
  for (;;) {
    // A pending snapshot is written even when stop() came meanwhile: stop() waits for it.
    cv_.wait(lock, [this] { return pending_ != nullptr || stopping_; });
    if (pending_ == nullptr) return;
    const std::shared_ptr<const world::World::SnapshotCopy> copy = std::move(pending_);
    const uint64_t tick = tick_;
    const double copy_ms = copy_ms_;
    lock.unlock();
    using C = std::chrono::steady_clock;
    const auto t0 = C::now();
    world::World::encode_snapshot(*copy, bytes_);
    const auto t1 = C::now();
    auto saved = write_file_atomic(path_, bytes_);
    const auto t2 = C::now();
    const auto ms = [](C::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
    if (saved.ok()) {
      written_.fetch_add(1, std::memory_order_relaxed);
      log_.write(LogCategory::kServer, spdlog::level::info,
                 "snapshot of tick {} written to {} ({:.1f} MB): the tick thread copied it in {:.2f} ms; encoding "
                 "took {:.1f} ms and writing {:.1f} ms on the snapshot thread",
                 tick, path_, static_cast<double>(bytes_.size()) / 1e6, copy_ms, ms(t1 - t0), ms(t2 - t1));
    } else {
      failed_.fetch_add(1, std::memory_order_relaxed);
      log_.write(LogCategory::kServer, spdlog::level::err, "periodic snapshot of tick {}: {}", tick,
                 saved.error().to_string());
    }
    lock.lock();
    busy_ = false;
  }
}

}  // namespace guff::server
