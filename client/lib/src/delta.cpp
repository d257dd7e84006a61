#include "guff/client/delta.h"

#include <algorithm>

#include "guff/wire/joints_delta_codec.h"

namespace guff::client {

DeltaResolver::DeltaResolver(size_t frames, size_t max_joints, size_t max_characters)
    : history_(frames, max_joints), headers_(frames, max_characters) {}

void DeltaResolver::recycle(guff::v1::Frame& frame) {
  for (guff::v1::CharacterFrame& c : *frame.mutable_characters()) {
    if (positions_.size() >= pool_bound_) return;
    positions_.take(c);
  }
}

DeltaResolution DeltaResolver::resolve(guff::v1::Frame& frame) {
  DeltaResolution r;
  // Compact headers first: they restore the format the poses are resolved by.
  bool any_header = false;
  for (guff::v1::CharacterFrame& c : *frame.mutable_characters()) {
    if (c.header().empty()) continue;
    if (!any_header) headers_.begin_frame(frame.tick());
    any_header = true;
    uint32_t ticks = 0;
    const net::HeaderBaseline* base = nullptr;
    if (!net::read_header_ticks(c.header(), ticks) ||
        (ticks != 0 && (ticks > frame.tick() || (base = headers_.find(frame.tick() - ticks, c.id())) == nullptr))) {
      ++r.unresolved_headers;
      continue;
    }
    net::HeaderBaseline b;
    if (net::decode_header(c.header(), base, b) != net::HeaderDecode::kOk) {
      ++r.unresolved_headers;
      continue;
    }
    net::apply_header(b.value, c, positions_);
    c.mutable_header()->clear();  // keeps its capacity
    headers_.add(c.id(), b);
    ++r.headers;
  }
  if (any_header) {
    headers_.commit();
    pool_bound_ = std::max(pool_bound_, 2 * r.headers);
  }
  bool any = false;
  for (guff::v1::CharacterFrame& c : *frame.mutable_characters()) {
    if (c.format() != guff::v1::POSE_JOINTS_QUANTIZED_DELTA) continue;
    if (!any) history_.begin_frame(frame.tick());  // frames without delta records leave the history alone
    any = true;
    net::JointsRecordHeader h;
    if (!net::read_joints_record_header(c.pose(), h)) {
      ++r.malformed;
      continue;
    }
    net::JointsHistory::Found base;
    size_t n = 0;
    if (h.delta) {
      if (h.ticks > frame.tick() || !history_.find(frame.tick() - h.ticks, c.id(), base)) {
        ++r.unresolved;
        continue;
      }
      n = base.codes.size();
    } else {
      n = static_cast<size_t>(h.joints);
    }
    if (codes_.size() < n) codes_.resize(n);
    const std::span<net::JointCode> codes(codes_.data(), n);
    float step = 0.0f;
    const net::JointsDecode d = net::decode_joint_codes(c.pose(), base.codes, base.step, codes, step);
    if (d == net::JointsDecode::kBaselineMismatch || d == net::JointsDecode::kNoBaseline) {
      ++r.unresolved;
      continue;
    }
    if (d != net::JointsDecode::kOk) {
      ++r.malformed;
      continue;
    }
    if (h.delta) {
      std::string* pose = c.mutable_pose();
      pose->clear();  // keeps its capacity
      net::encode_joints_key(codes, step, *pose);
      ++r.deltas;
    } else {
      ++r.keys;
    }
    history_.add(c.id(), codes, step);
  }
  if (any) {
    history_.commit();
    r.ack_tick = frame.tick();
  }
  r.missing = r.unresolved > 0 || r.unresolved_headers > 0;
  return r;
}

}  // namespace guff::client
