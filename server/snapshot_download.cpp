#include "snapshot_download.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <optional>
#include <utility>

#include "guff/base/assert.h"
#include "guff/base/crc32c.h"
#include "rpc_validation.h"
#include "server_limits.h"

namespace guff::server {

grpc::Status SnapshotRateLimit::take(const std::string& client, std::chrono::steady_clock::time_point now) {
  Bucket& b = buckets_[client];
  if (b.last.time_since_epoch().count() == 0) b = {limits::kBinarySnapshotBurst, now};
  b.tokens = std::min(limits::kBinarySnapshotBurst, b.tokens + std::chrono::duration<double>(now - b.last).count() *
                                                                   limits::kBinarySnapshotsPerSecond);
  b.last = now;
  if (b.tokens < 1.0)
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        fmt::format("the world's binary snapshot (GetSnapshot with include_binary, DownloadSnapshot): "
                                    "at most {:g} per second per client (a burst of {:g}); retry later, or call "
                                    "GetSnapshot without include_binary",
                                    limits::kBinarySnapshotsPerSecond, limits::kBinarySnapshotBurst));
  b.tokens -= 1.0;
  return grpc::Status::OK;
}

void SnapshotRateLimit::refund(const std::string& client) {
  Bucket& b = buckets_[client];
  b.tokens = std::min(limits::kBinarySnapshotBurst, b.tokens + 1.0);
}

SnapshotEncoder::SnapshotEncoder(size_t slots, double max_seconds, Log& log)
    : max_seconds_(max_seconds), log_(log), slots_(slots) {
  thread_ = std::thread([this] { run(); });
}

SnapshotEncoder::~SnapshotEncoder() { stop(); }

grpc::Status SnapshotEncoder::take(const world::World& world, const std::string& client, std::function<void()> cancel,
                                   size_t* slot) {
  std::unique_lock lock(mu_);
  if (stopping_) return grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down");
  for (const Slot& s : slots_)
    if (s.busy && s.client == client)
      return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                          "one binary snapshot at a time per client: this client's previous GetSnapshot with "
                          "include_binary or DownloadSnapshot has not ended; retry when it has");
  auto free = std::find_if(slots_.begin(), slots_.end(), [](const Slot& s) { return !s.busy; });
  if (free == slots_.end())
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        fmt::format("{} binary snapshots are being sent (the server's limit); retry in a few seconds",
                                    slots_.size()));
  free->busy = true;
  free->client = client;
  free->cancel = std::move(cancel);
  free->deadline = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                          std::chrono::duration<double>(max_seconds_));
  *slot = static_cast<size_t>(free - slots_.begin());
  // The copy is the slot holder's from here: the io thread fills it outside the lock.
  std::shared_ptr<world::World::SnapshotCopy>& copy = free->copy;
  lock.unlock();
  world.copy_snapshot(copy);
  return grpc::Status::OK;
}

void SnapshotEncoder::encode(size_t slot, Done done) {
  {
    std::lock_guard lock(mu_);
    GUFF_ASSERT(slot < slots_.size() && slots_[slot].busy);
    jobs_.push_back({slot, std::move(done)});
  }
  cv_.notify_one();
}

void SnapshotEncoder::release(size_t slot) {
  std::vector<uint8_t> bytes;  // freed outside the lock
  {
    std::lock_guard lock(mu_);
    GUFF_ASSERT(slot < slots_.size() && slots_[slot].busy);
    Slot& s = slots_[slot];
    s.busy = false;
    s.client.clear();
    s.cancel = nullptr;
    bytes.swap(s.bytes);
  }
}

void SnapshotEncoder::stop() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void SnapshotEncoder::run() {
  std::unique_lock lock(mu_);
  for (;;) {
    // The watchdog: a slot held past its deadline is cancelled once.
    const auto now = std::chrono::steady_clock::now();
    for (Slot& s : slots_)
      if (s.busy && s.cancel && now >= s.deadline) {
        log_.write(LogCategory::kRejected, spdlog::level::warn,
                   "binary snapshot for {}: cancelled after {:g} s (--snapshot-download-seconds)", s.client,
                   max_seconds_);
        std::function<void()> cancel = std::move(s.cancel);
        s.cancel = nullptr;
        cancel();  // ServerContext::TryCancel: no reaction runs inline, so the lock may be held
      }
    if (stopping_) break;
    if (jobs_.empty()) {
      cv_.wait_for(lock, std::chrono::milliseconds(250));
      continue;
    }
    Job job = std::move(jobs_.front());
    jobs_.erase(jobs_.begin());
    Slot& s = slots_[job.slot];
    const std::shared_ptr<const world::World::SnapshotCopy> copy = s.copy;
    std::vector<uint8_t> bytes = std::move(s.bytes);
    lock.unlock();
    world::World::encode_snapshot(*copy, bytes);
    Encoded e;
    e.crc32c = crc32c(bytes);
    e.tick = world::World::snapshot_tick(*copy);
    e.time = world::World::snapshot_time(*copy);
    lock.lock();
    s.bytes = std::move(bytes);
    e.bytes = s.bytes;  // stays put until release(): nothing else touches the slot's bytes
    lock.unlock();
    job.done(&e);
    lock.lock();
  }
  std::vector<Job> left;
  left.swap(jobs_);
  lock.unlock();
  for (Job& j : left) j.done(nullptr);
}

namespace {

class Download final : public grpc::ServerWriteReactor<guff::v1::SnapshotChunk> {
 public:
  Download(grpc::CallbackServerContext* ctx, const DownloadParts& parts, std::string client, uint32_t chunk_bytes)
      : ctx_(ctx), p_(parts), client_(std::move(client)), chunk_bytes_(chunk_bytes), peer_(ctx->peer()) {
    boost::asio::post(p_.io, [this] { admit(); });
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      finish(grpc::Status(grpc::StatusCode::CANCELLED, "the download was cancelled"));
      return;
    }
    if (offset_ >= bytes_.size()) {
      finish(grpc::Status::OK);
      return;
    }
    write_next();
  }

  void OnDone() override {
    if (slot_) p_.encoder.release(*slot_);
    delete this;
  }

 private:
  // io thread.
  void admit() {
    if (p_.stopping.load()) return finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
    if (grpc::Status s = p_.rate.take(client_, std::chrono::steady_clock::now()); !s.ok()) return finish(s);
    size_t slot = 0;
    grpc::CallbackServerContext* ctx = ctx_;
    // The watchdog may cancel only while the slot is held, and the slot is released in OnDone,
    // before this reactor goes: ctx is alive whenever cancel runs.
    if (grpc::Status s = p_.encoder.take(
            p_.world, client_, [ctx] { ctx->TryCancel(); }, &slot);
        !s.ok()) {
      p_.rate.refund(client_);
      return finish(s);
    }
    slot_ = slot;
    p_.encoder.encode(slot, [this](const SnapshotEncoder::Encoded* e) { encoded(e); });
  }

  // Encoder thread.
  void encoded(const SnapshotEncoder::Encoded* e) {
    if (e == nullptr) return finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
    bytes_ = e->bytes;
    chunk_.set_total_bytes(bytes_.size());
    chunk_.set_crc32c(e->crc32c);
    chunk_.set_tick(e->tick);
    chunk_.set_time(e->time);
    p_.log.write(LogCategory::kStreamStart, spdlog::level::info, "binary snapshot for {} at {}: {} bytes, tick {}",
                 client_, printable(peer_), bytes_.size(), e->tick);
    write_next();
  }

  // One write in flight: the next chunk is built once the previous one is done.
  void write_next() {
    const size_t n = std::min<size_t>(chunk_bytes_, bytes_.size() - offset_);
    chunk_.set_offset(offset_);
    chunk_.set_data(bytes_.data() + offset_, n);
    offset_ += n;
    if (offset_ > n) {  // after the first chunk: no header
      chunk_.clear_total_bytes();
      chunk_.clear_crc32c();
      chunk_.clear_tick();
      chunk_.clear_time();
    }
    StartWrite(&chunk_);
  }

  void finish(const grpc::Status& status) {
    if (!status.ok())
      p_.log.write(LogCategory::kRejected, spdlog::level::warn, "DownloadSnapshot from {} ({}): {} \"{}\"", client_,
                   printable(peer_), code_name(status.error_code()), printable(status.error_message()));
    Finish(status);
  }

  grpc::CallbackServerContext* const ctx_;
  const DownloadParts p_;
  const std::string client_;
  const uint32_t chunk_bytes_;
  const std::string peer_;
  std::optional<size_t> slot_;  // set on the io thread before encode(); read in OnDone
  std::span<const uint8_t> bytes_;
  size_t offset_ = 0;
  guff::v1::SnapshotChunk chunk_;
};

}  // namespace

grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* start_download(grpc::CallbackServerContext* ctx,
                                                                  const DownloadParts& parts, std::string client,
                                                                  uint32_t chunk_bytes) {
  return new Download(ctx, parts, std::move(client), chunk_bytes);
}

}  // namespace guff::server
