#include "guff/wire/pose_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "bit_stream.h"
#include "smallest_three.h"

namespace guff::net {
namespace {

static_assert(sizeof(float) == 4, "float32 wire format");

void put_bytes(std::string& out, const void* p, size_t n) { out.append(static_cast<const char*>(p), n); }
void put_f32(std::string& out, float v) { put_bytes(out, &v, 4); }
void put_u16(std::string& out, uint16_t v) {
  const char b[2] = {static_cast<char>(v & 0xff), static_cast<char>(v >> 8)};
  out.append(b, 2);
}
float get_f32(const char* p) {
  float v;
  std::memcpy(&v, p, 4);
  return v;
}
uint16_t get_u16(const char* p) {
  return static_cast<uint16_t>(static_cast<uint8_t>(p[0]) | (static_cast<uint8_t>(p[1]) << 8));
}

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

void encode_joints_f32(std::span<const Transform> pose, std::string& out) {
  const size_t start = out.size();
  out.resize(start + pose.size() * 28);
  char* p = out.data() + start;
  for (const Transform& t : pose) {
    const float v[7] = {t.translation.x, t.translation.y, t.translation.z, t.rotation.x,
                        t.rotation.y,    t.rotation.z,    t.rotation.w};
    std::memcpy(p, v, sizeof v);
    p += sizeof v;
  }
}

bool decode_joints_f32(std::string_view in, std::span<Transform> out) {
  if (in.size() != out.size() * 28) return false;
  for (size_t j = 0; j < out.size(); ++j) {
    const char* p = in.data() + j * 28;
    out[j].translation = Vec3(get_f32(p), get_f32(p + 4), get_f32(p + 8));
    out[j].rotation = Quat(get_f32(p + 24), get_f32(p + 12), get_f32(p + 16), get_f32(p + 20));
  }
  return true;
}

namespace {

// The code for v in [lo, hi] on the grid lo + (hi - lo) * q / steps; scale = steps / (hi - lo).
// t = (v - lo) * scale is within ~0.01 of its exact value, so q0 = round(t) is the exact rounding
// except when t lies within 0.05 of a midpoint; there the neighbour on that side is compared by
// its value as decoders compute it (dequantize_unit), the nearer one kept (ties: the lower code).
// Either way the kept code is the exact rounding or decodes nearer than it, so the error is at most
// half a step plus the decoder's own rounding (docs/wire-format.md "Error bounds"); and only about
// one value in ten costs the two divisions of a decode.
uint32_t grid_code(float v, float lo, float hi, float scale, uint32_t steps) {
  const float t = (v - lo) * scale + 0.5f;
  const uint32_t q0 = std::min(static_cast<uint32_t>(std::max(t, 0.0f)), steps);
  const float frac = t - static_cast<float>(q0);
  uint32_t other = q0;
  if (frac < 0.05f && q0 > 0) other = q0 - 1;
  else if (frac > 0.95f && q0 < steps) other = q0 + 1;
  if (other == q0) return q0;
  const float e0 = std::fabs(dequantize_unit(q0, lo, hi, steps) - v);
  const float e1 = std::fabs(dequantize_unit(other, lo, hi, steps) - v);
  return e1 < e0 || (e1 == e0 && other < q0) ? other : q0;
}

// Below this, R is raised so that the translation grid's arithmetic stays in normal floats.
constexpr float kMinRange = 0x1p-64f;

}  // namespace

void encode_joints_quantized(std::span<const Transform> local, std::span<const Transform> bind_local,
                             std::string& out) {
  const size_t n = std::min<size_t>(local.size(), 0xffff);
  // Pass 1: which translations move away from the bind pose, and the range that covers them.
  float range = 0.0f;
  size_t sent_count = 0;
  const auto is_sent = [&](size_t j) {
    if (j >= bind_local.size()) return true;
    const Vec3 d = glm::abs(local[j].translation - bind_local[j].translation);
    return std::max(d.x, std::max(d.y, d.z)) > kStaticTolerance;
  };
  for (size_t j = 0; j < n; ++j) {
    if (!is_sent(j)) continue;
    ++sent_count;
    const Vec3 a = glm::abs(local[j].translation);
    for (int c = 0; c < 3; ++c)
      if (std::isfinite(a[c])) range = std::max(range, a[c]);
  }
  if (sent_count > 0) range = std::max(range, kMinRange);
  // Pass 2 writes straight into the string, sized once: 6 header bytes, then per joint
  // 1 + 2 + 3 * kRotationBits bits, plus 48 bits per sent translation.
  const size_t bits_total = n * (3 + 3 * kRotationBits) + sent_count * 48;
  const size_t start = out.size();
  out.resize(start + 6 + (bits_total + 7) / 8);
  char* head = out.data() + start;
  head[0] = static_cast<char>(n & 0xff);
  head[1] = static_cast<char>(n >> 8);
  std::memcpy(head + 2, &range, 4);
  auto* bytes = reinterpret_cast<unsigned char*>(head + 6);
  uint64_t acc = 0;
  int count = 0;
  size_t at = 0;
  const auto put = [&](uint32_t value, int nbits) {
    acc |= static_cast<uint64_t>(value) << count;
    count += nbits;
    if (count >= 32) {  // flush 4 whole bytes
      for (int i = 0; i < 4; ++i) bytes[at++] = static_cast<unsigned char>(acc >> (8 * i));
      acc >>= 32;
      count -= 32;
    }
  };
  const float r = range > 0.0f ? range : 1.0f;
  const float t_scale = 65535.0f / (2.0f * r);
  for (size_t j = 0; j < n; ++j) {
    const bool sent = is_sent(j);
    put((sent ? 1u : 0u) | (rotation_word(local[j].rotation) << 1), 3 + 3 * kRotationBits);
    if (sent) {
      const Vec3& t = local[j].translation;
      uint32_t code[3];
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(std::isfinite(t[c]) ? t[c] : 0.0f, -r, r);
        code[c] = grid_code(v, -r, r, t_scale, 0xffffu);
      }
      put(code[0] | (code[1] << 16), 32);
      put(code[2], 16);
    }
  }
  while (count > 0) {
    bytes[at++] = static_cast<unsigned char>(acc);
    acc >>= 8;
    count -= 8;
  }
  out.resize(start + 6 + at);
}

int joints_in_quantized(std::string_view in) {
  if (in.size() < 6) return -1;
  return get_u16(in.data());
}

bool decode_joints_quantized(std::string_view in, std::span<const Transform> bind_local, std::span<Transform> out) {
  if (joints_in_quantized(in) != static_cast<int>(out.size())) return false;
  const float range = get_f32(in.data() + 2);
  if (!std::isfinite(range) || range < 0.0f) return false;
  const float r = range > 0.0f ? range : 1.0f;
  BitReader bits(in.substr(6));
  for (size_t j = 0; j < out.size(); ++j) {
    uint32_t sent = 0, largest = 0;
    if (!bits.get(1, sent) || !bits.get(2, largest)) return false;
    uint32_t codes[3];
    for (uint32_t& q : codes)
      if (!bits.get(kRotationBits, q)) return false;
    out[j].rotation = rotation_of_codes(largest, codes);
    if (sent != 0) {
      float t[3];
      for (float& v : t) {
        uint32_t q = 0;
        if (!bits.get(16, q)) return false;
        v = dequantize_unit(q, -r, r, 0xffffu);
      }
      out[j].translation = Vec3(t[0], t[1], t[2]);
    } else {
      if (j >= bind_local.size()) return false;
      out[j].translation = bind_local[j].translation;
    }
  }
  // Only the final partial byte's padding may remain.
  return bits.remaining_bytes() == 0;
}

void encode_vertices_f32(std::span<const Vec3> positions, std::string& out) {
  put_bytes(out, positions.data(), positions.size() * sizeof(Vec3));
  static_assert(sizeof(Vec3) == 12, "packed Vec3");
}

int vertices_in_f32(std::string_view in) { return in.size() % 12 == 0 ? static_cast<int>(in.size() / 12) : -1; }

bool decode_vertices_f32(std::string_view in, std::span<Vec3> out) {
  if (vertices_in_f32(in) != static_cast<int>(out.size())) return false;
  if (!in.empty()) std::memcpy(out.data(), in.data(), in.size());  // an empty span's data() may be null
  return true;
}

void encode_vertices_q16(std::span<const Vec3> positions, std::string& out) {
  Aabb box;
  for (const Vec3& p : positions)
    if (finite(p)) box.add(p);
  if (box.empty()) box = Aabb{Vec3(0.0f), Vec3(0.0f)};
  for (float v : {box.min.x, box.min.y, box.min.z, box.max.x, box.max.y, box.max.z}) put_f32(out, v);
  out.reserve(out.size() + positions.size() * 6);
  Vec3 scale;
  for (int c = 0; c < 3; ++c) scale[c] = box.max[c] > box.min[c] ? 65535.0f / (box.max[c] - box.min[c]) : 0.0f;
  for (const Vec3& p : positions) {
    for (int c = 0; c < 3; ++c) {
      const float lo = box.min[c], hi = box.max[c];
      const float v = std::isfinite(p[c]) ? std::clamp(p[c], lo, hi) : lo;
      put_u16(out, hi > lo ? static_cast<uint16_t>(grid_code(v, lo, hi, scale[c], 0xffffu)) : uint16_t{0});
    }
  }
}

int vertices_in_q16(std::string_view in) {
  if (in.size() < 24 || (in.size() - 24) % 6 != 0) return -1;
  return static_cast<int>((in.size() - 24) / 6);
}

bool decode_vertices_q16(std::string_view in, std::span<Vec3> out) {
  if (vertices_in_q16(in) != static_cast<int>(out.size())) return false;
  Vec3 lo, hi;
  for (int c = 0; c < 3; ++c) {
    lo[c] = get_f32(in.data() + 4 * c);
    hi[c] = get_f32(in.data() + 12 + 4 * c);
  }
  if (!finite(lo) || !finite(hi)) return false;
  const char* p = in.data() + 24;
  for (Vec3& v : out) {
    for (int c = 0; c < 3; ++c, p += 2)
      v[c] = hi[c] > lo[c] ? dequantize_unit(get_u16(p), lo[c], hi[c], 0xffffu) : lo[c];
  }
  return true;
}

float heading_of(const Quat& q) { return 2.0f * std::atan2(q.z, q.w); }

Quat rotation_of_heading(float heading) { return Quat(std::cos(0.5f * heading), 0.0f, 0.0f, std::sin(0.5f * heading)); }

}  // namespace guff::net
