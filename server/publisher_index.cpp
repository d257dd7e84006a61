// The publisher's job index (publisher.h, Publisher::JobIndex): (character, format, observed
// clock) -> the tick's job, so that streams needing the same encoding share it.
#include <algorithm>
#include <bit>

#include "publisher.h"

namespace guff::server {
namespace {

using guff::v1::PoseFormat;

uint64_t mix(uint64_t x) {  // splitmix64's finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

void Publisher::JobIndex::clear() {
  count_ = 0;
  if (++stamp_ == 0) {  // wrapped: forget every old stamp once
    for (Slot& s : slots_) s.stamp = 0;
    stamp_ = 1;
  }
}

uint32_t Publisher::JobIndex::find_or_insert(const Job& job, uint32_t next, bool* fresh) {
  if ((count_ + 1) * 2 > slots_.size()) grow();
  const double fps = job.own_pose ? 0.0 : job.fps;  // every rate that sees the tick's pose shares it
  const int32_t format = static_cast<int32_t>(job.format);
  const uint64_t h = mix((static_cast<uint64_t>(job.id) << 8) ^ static_cast<uint64_t>(format) ^
                         (std::bit_cast<uint64_t>(fps) * 0x9e3779b97f4a7c15ull));
  const size_t mask = slots_.size() - 1;
  for (size_t i = static_cast<size_t>(h) & mask;; i = (i + 1) & mask) {
    Slot& s = slots_[i];
    if (s.stamp != stamp_) {
      s = Slot{job.id, format, fps, next, stamp_};
      ++count_;
      *fresh = true;
      return next;
    }
    if (s.id == job.id && s.format == format && s.fps == fps) {
      *fresh = false;
      return s.value;
    }
  }
}

void Publisher::JobIndex::grow() {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(std::max<size_t>(64, old.size() * 2), Slot{0, 0, 0.0, 0, 0});
  const uint32_t live = stamp_;
  count_ = 0;
  for (const Slot& s : old) {
    if (s.stamp != live) continue;
    bool fresh = false;
    const Job job{s.id, static_cast<PoseFormat>(s.format), s.fps, s.fps == 0.0};
    find_or_insert(job, s.value, &fresh);
  }
}

}  // namespace guff::server
