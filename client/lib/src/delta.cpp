#include "guff/client/delta.h"

#include "guff/wire/joints_delta_codec.h"

namespace guff::client {

DeltaResolver::DeltaResolver(size_t frames, size_t max_joints) : history_(frames, max_joints) {}

DeltaResolution DeltaResolver::resolve(guff::v1::Frame& frame) {
  DeltaResolution r;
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
    r.missing = r.unresolved > 0;
  }
  return r;
}

}  // namespace guff::client
