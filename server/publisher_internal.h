#pragma once
// Helpers shared by the publisher's translation units (publisher.cpp, publisher_encode.cpp).

#include <chrono>
#include <cstddef>
#include <cstdint>

#include "guff/base/math.h"
#include "guff/v1/guff.pb.h"

namespace guff::server::detail {

inline bool joint_format(guff::v1::PoseFormat f) {
  return f == guff::v1::POSE_LOCAL_F32 || f == guff::v1::POSE_MODEL_F32 || f == guff::v1::POSE_JOINTS_QUANTIZED ||
         f == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
}

// pick_slot_'s value for a pick that shares its job's record.
inline constexpr uint32_t kNoSlot = UINT32_MAX;

inline void set_vec(guff::v1::Vec3* out, const Vec3& v) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

inline size_t varint_size(uint64_t v) {
  size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

inline int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace guff::server::detail
