#include "load_count.h"

#include <chrono>

namespace guff::cli {
namespace {

bool read_varint(const uint8_t*& p, const uint8_t* end, uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (p == end) return false;
    const uint8_t b = *p++;
    v |= static_cast<uint64_t>(b & 0x7f) << shift;
    if (b < 0x80) return true;
  }
  return false;
}

int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

bool scan_frame(const uint8_t* p, size_t size, FrameScan& out) {
  out = FrameScan{};
  const uint8_t* const end = p + size;
  while (p < end) {
    uint64_t key = 0;
    if (!read_varint(p, end, key)) return false;
    const uint64_t field = key >> 3;
    uint64_t v = 0;
    switch (key & 7) {
      case 0:  // varint
        if (!read_varint(p, end, v)) return false;
        if (field == 1) out.tick = v;
        else if (field == 3) out.sampled_unix_ns = static_cast<int64_t>(v);
        else if (field == 4) out.drops = v;
        break;
      case 1:  // fixed64 (server_time, fps)
        if (end - p < 8) return false;
        p += 8;
        break;
      case 2:  // length-delimited: a CharacterFrame (field 5), skipped unparsed
        if (!read_varint(p, end, v) || v > static_cast<uint64_t>(end - p)) return false;
        p += v;
        if (field == 5) ++out.characters;
        break;
      case 5:  // fixed32
        if (end - p < 4) return false;
        p += 4;
        break;
      default: return false;
    }
  }
  return true;
}

CountingStream::CountingStream(const client::Connection& c, const guff::v1::ClientReport& report,
                               const std::atomic<bool>& measuring, std::atomic<uint64_t>& frames)
    : channel_(c.new_channel()), stub_(channel_), measuring_(measuring), frames_(frames) {
  c.authorize(ctx_);
  const std::string bytes = report.SerializeAsString();
  grpc::Slice slice(bytes);
  report_ = grpc::ByteBuffer(&slice, 1);
}

void CountingStream::start() {
  stub_.PrepareBidiStreamingCall(&ctx_, "/guff.v1.Guff/Stream", grpc::StubOptions(), this);
  StartWrite(&report_);
  StartRead(&frame_);
  StartCall();
}

void CountingStream::OnReadDone(bool ok) {
  if (!ok) return;  // the stream is ending: OnDone has the status
  const int64_t received = unix_ns_now();
  const size_t size = frame_.Length();
  FrameScan scan;
  bool scanned = false;
  if (frame_.Dump(&slices_).ok()) {
    if (slices_.size() == 1) {
      scanned = scan_frame(slices_[0].begin(), size, scan);
    } else {
      flat_.clear();
      for (const grpc::Slice& s : slices_) flat_.append(reinterpret_cast<const char*>(s.begin()), s.size());
      scanned = scan_frame(reinterpret_cast<const uint8_t*>(flat_.data()), flat_.size(), scan);
    }
  }
  slices_.clear();
  frame_.Clear();
  Figures& me = figures_;
  if (!scanned) {
    ++me.malformed;
  } else if (!measuring_.load()) {  // warm-up, or the window has closed
    if (!me.counted) me.drops_before = scan.drops;
  } else {
    me.counted = true;
    me.drops_now = scan.drops;
    me.bytes += size;
    me.character_frames += scan.characters;
    me.latencies.push_back(static_cast<double>(received - scan.sampled_unix_ns) * 1e-6);
    frames_.fetch_add(1, std::memory_order_relaxed);
  }
  StartRead(&frame_);
}

void CountingStream::OnDone(const grpc::Status& status) {
  std::lock_guard lock(mu_);
  status_ = status;
  done_ = true;
  cv_.notify_all();
}

grpc::Status CountingStream::stop() {
  ctx_.TryCancel();
  std::unique_lock lock(mu_);
  cv_.wait(lock, [this] { return done_; });
  return status_;
}

}  // namespace guff::cli
