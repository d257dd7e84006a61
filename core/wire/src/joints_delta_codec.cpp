#include "guff/wire/joints_delta_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "bit_stream.h"
#include "guff/wire/pose_codec.h"
#include "smallest_three.h"

namespace guff::net {
namespace {

constexpr int kMaxRotationOrder = 9;
constexpr int kMaxTranslationOrder = 15;
constexpr uint32_t kRawRotationBits = 2 + 3 * kRotationBits;  // 29

uint32_t zigzag(int32_t d) {
  return d >= 0 ? static_cast<uint32_t>(d) << 1 : (static_cast<uint32_t>(-(d + 1)) << 1) | 1u;
}
int64_t unzigzag(uint64_t v) { return (v & 1u) ? -static_cast<int64_t>(v >> 1) - 1 : static_cast<int64_t>(v >> 1); }

// Exp-Golomb of order k: m = (v >> k) + 1 with z = floor(log2 m): z zero bits, a one bit, the low
// z bits of m, the low k bits of v. 2z + 1 + k bits.
uint32_t eg_bits(uint32_t v, int k) {
  const uint32_t m = (v >> k) + 1u;
  const int z = 31 - std::countl_zero(m);
  return static_cast<uint32_t>(2 * z + 1 + k);
}
void put_eg(BitWriter& w, uint32_t v, int k) {
  const uint32_t m = (v >> k) + 1u;
  const int z = 31 - std::countl_zero(m);
  w.put(1u << z, z + 1);   // z zeros, then the one
  if (z > 0) w.put(m, z);  // the low z bits of m (put masks)
  if (k > 0) w.put(v, k);
}
// At most 27 leading zeros: no value the format allows needs more (translation residuals are
// below 2^26), so a longer run is malformed and the value never overflows.
bool get_eg(BitReader& r, int k, uint64_t& v) {
  int z = 0;
  for (;;) {
    uint32_t b = 0;
    if (!r.get(1, b)) return false;
    if (b) break;
    if (++z > 27) return false;
  }
  uint32_t low = 0, rest = 0;
  if (z > 0 && !r.get(z, low)) return false;
  if (k > 0 && !r.get(k, rest)) return false;
  const uint64_t m = (uint64_t{1} << z) | low;
  v = ((m - 1) << k) | rest;
  return true;
}

uint32_t largest_of(uint32_t rotation) { return rotation & 3u; }
uint32_t code_of(uint32_t rotation, int k) { return (rotation >> (2 + k * kRotationBits)) & kRotationMax; }
bool sent_of(uint32_t rotation) { return (rotation & kJointSentBit) != 0; }

// The encoder's choices for one record (docs/wire-format.md "What guff's delta encoder does").
struct Plan {
  int kr = 0, kt = 0;
};

bool changed(const JointCode& c, const JointCode& ref) { return !(c == ref); }

uint32_t rotation_zigzag(const JointCode& c, const JointCode& ref, int i) {
  return zigzag(static_cast<int32_t>(code_of(c.rotation, i)) - static_cast<int32_t>(code_of(ref.rotation, i)));
}

uint32_t rotation_residual_bits(const JointCode& c, const JointCode& ref, int k) {
  uint32_t bits = 0;
  for (int i = 0; i < 3; ++i) bits += eg_bits(rotation_zigzag(c, ref, i), k);
  return bits;
}

// eg_bits of the small values (most residuals are) for every order, so that the plan's search
// over orders is table lookups: the plan is the encoder's main cost.
constexpr int kTableValues = 128;
struct EgTable {
  uint8_t bits[kTableValues][kMaxTranslationOrder + 1];
};
constexpr EgTable make_eg_table() {
  EgTable t{};
  for (uint32_t v = 0; v < kTableValues; ++v)
    for (int k = 0; k <= kMaxTranslationOrder; ++k) {
      const uint32_t m = (v >> k) + 1u;
      t.bits[v][k] = static_cast<uint8_t>(2 * (31 - std::countl_zero(m)) + 1 + k);
    }
  return t;
}
constexpr EgTable kEgTable = make_eg_table();
uint32_t eg_bits_fast(uint32_t v, int k) { return v < kTableValues ? kEgTable.bits[v][k] : eg_bits(v, k); }

// The first order with the least total (the rule the golden vectors fix).
template <size_t N>
int first_minimum(const uint64_t (&total)[N]) {
  int best = 0;
  for (int k = 1; k < static_cast<int>(N); ++k)
    if (total[k] < total[best]) best = k;
  return best;
}

Plan plan(std::span<const JointCode> codes, std::span<const JointCode> ref, bool key) {
  uint64_t rot[kMaxRotationOrder + 1] = {};
  uint64_t tra[kMaxTranslationOrder + 1] = {};
  for (size_t j = 0; j < codes.size(); ++j) {
    const JointCode& c = codes[j];
    const JointCode& r = key ? kKeyReference : ref[j];
    if (!changed(c, r)) continue;
    if (largest_of(c.rotation) == largest_of(r.rotation)) {
      const uint32_t v0 = rotation_zigzag(c, r, 0), v1 = rotation_zigzag(c, r, 1), v2 = rotation_zigzag(c, r, 2);
      for (int k = 0; k <= kMaxRotationOrder; ++k)
        rot[k] += std::min(eg_bits_fast(v0, k) + eg_bits_fast(v1, k) + eg_bits_fast(v2, k), kRawRotationBits);
    }
    if (sent_of(c.rotation)) {
      const uint32_t t0 = zigzag(c.t[0] - r.t[0]), t1 = zigzag(c.t[1] - r.t[1]), t2 = zigzag(c.t[2] - r.t[2]);
      for (int k = 0; k <= kMaxTranslationOrder; ++k)
        tra[k] += eg_bits_fast(t0, k) + eg_bits_fast(t1, k) + eg_bits_fast(t2, k);
    }
  }
  return Plan{first_minimum(rot), first_minimum(tra)};
}

void put_u16(std::string& out, uint16_t v) {
  out.push_back(static_cast<char>(v & 0xff));
  out.push_back(static_cast<char>(v >> 8));
}
uint16_t get_u16(const char* p) {
  return static_cast<uint16_t>(static_cast<uint8_t>(p[0]) | (static_cast<uint8_t>(p[1]) << 8));
}

void put_stream(std::span<const JointCode> codes, std::span<const JointCode> ref, bool key, const Plan& p,
                std::string& out) {
  out.push_back(static_cast<char>(p.kr | (p.kt << 4)));
  BitWriter w(out);
  for (size_t j = 0; j < codes.size(); ++j) {
    const JointCode& c = codes[j];
    const JointCode& r = key ? kKeyReference : ref[j];
    if (!changed(c, r)) {
      w.put(0, 1);
      continue;
    }
    w.put(1, 1);
    const bool raw =
        largest_of(c.rotation) != largest_of(r.rotation) || rotation_residual_bits(c, r, p.kr) > kRawRotationBits;
    w.put(raw ? 1u : 0u, 1);
    if (raw) {
      w.put(c.rotation & ((1u << kRawRotationBits) - 1u), static_cast<int>(kRawRotationBits));
    } else {
      for (int i = 0; i < 3; ++i)
        put_eg(w, zigzag(static_cast<int32_t>(code_of(c.rotation, i)) - static_cast<int32_t>(code_of(r.rotation, i))),
               p.kr);
    }
    const bool sent = sent_of(c.rotation);
    w.put(sent ? 1u : 0u, 1);
    if (sent)
      for (int i = 0; i < 3; ++i) put_eg(w, zigzag(c.t[i] - r.t[i]), p.kt);
  }
  w.flush();
}

}  // namespace

float joints_delta_step(float range) {
  const float r = std::isfinite(range) ? std::max(range, 0x1p-64f) : 0x1p-64f;
  return r / 32767.5f;
}

float largest_translation(std::span<const Transform> joints, float more) {
  float m = std::isfinite(more) ? std::max(more, 0.0f) : 0.0f;
  for (const Transform& t : joints)
    for (int c = 0; c < 3; ++c)
      if (std::isfinite(t.translation[c])) m = std::max(m, std::fabs(t.translation[c]));
  return m;
}

void quantize_joints(std::span<const Transform> local, std::span<const Transform> bind_local, float step,
                     std::span<JointCode> out) {
  const double inv = 1.0 / static_cast<double>(step);
  for (size_t j = 0; j < local.size() && j < out.size(); ++j) {
    JointCode& c = out[j];
    c.rotation = rotation_word(local[j].rotation);
    bool sent = j >= bind_local.size();
    if (!sent) {
      const Vec3 d = glm::abs(local[j].translation - bind_local[j].translation);
      sent = std::max(d.x, std::max(d.y, d.z)) > kStaticTolerance;
    }
    if (!sent) {
      c.t[0] = c.t[1] = c.t[2] = 0;
      continue;
    }
    c.rotation |= kJointSentBit;
    for (int i = 0; i < 3; ++i) {
      const float v = local[j].translation[i];
      const double q = std::isfinite(v) ? std::nearbyint(static_cast<double>(v) * inv) : 0.0;
      c.t[i] = static_cast<int32_t>(
          std::clamp(q, -static_cast<double>(kMaxTranslationCode), static_cast<double>(kMaxTranslationCode)));
    }
  }
}

bool joints_of_codes(std::span<const JointCode> codes, float step, std::span<const Transform> bind_local,
                     std::span<Transform> out) {
  if (codes.size() != out.size()) return false;
  for (size_t j = 0; j < codes.size(); ++j) {
    const uint32_t rot = codes[j].rotation;
    const uint32_t kept[3] = {code_of(rot, 0), code_of(rot, 1), code_of(rot, 2)};
    out[j].rotation = rotation_of_codes(largest_of(rot), kept);
    if (sent_of(rot)) {
      out[j].translation = Vec3(static_cast<float>(codes[j].t[0]) * step, static_cast<float>(codes[j].t[1]) * step,
                                static_cast<float>(codes[j].t[2]) * step);
    } else {
      if (j >= bind_local.size()) return false;
      out[j].translation = bind_local[j].translation;
    }
  }
  return true;
}

uint16_t joint_codes_check(std::span<const JointCode> codes, float step) {
  uint32_t h = 2166136261u;
  const auto mix = [&h](uint32_t w) { h = (h ^ w) * 16777619u; };
  mix(std::bit_cast<uint32_t>(step));
  mix(static_cast<uint32_t>(codes.size()));
  for (const JointCode& c : codes) {
    mix(c.rotation);
    for (int32_t t : c.t) mix(static_cast<uint32_t>(t));
  }
  return static_cast<uint16_t>((h >> 16) ^ (h & 0xffffu));
}

void encode_joints_key(std::span<const JointCode> codes, float step, std::string& out) {
  out.push_back(static_cast<char>(kJointsKey));
  put_u16(out, static_cast<uint16_t>(std::min<size_t>(codes.size(), 0xffff)));
  char b[4];
  std::memcpy(b, &step, 4);
  out.append(b, 4);
  const std::span<const JointCode> n = codes.first(std::min<size_t>(codes.size(), 0xffff));
  put_stream(n, {}, true, plan(n, {}, true), out);
}

void encode_joints_delta(std::span<const JointCode> codes, std::span<const JointCode> baseline, float step,
                         uint32_t ticks, std::string& out) {
  out.push_back(static_cast<char>(kJointsDelta));
  uint32_t v = ticks;
  while (v >= 0x80) {
    out.push_back(static_cast<char>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
  put_u16(out, joint_codes_check(baseline, step));
  put_stream(codes, baseline, false, plan(codes, baseline, false), out);
}

const char* to_string(JointsDecode d) {
  switch (d) {
    case JointsDecode::kOk: return "ok";
    case JointsDecode::kMalformed: return "malformed record";
    case JointsDecode::kNoBaseline: return "delta without its baseline";
    case JointsDecode::kBaselineMismatch: return "delta against a different baseline";
    case JointsDecode::kCountMismatch: return "joint count differs from the type's";
  }
  return "?";
}

namespace {
// The header's size, or 0 when malformed.
size_t parse_header(std::string_view in, JointsRecordHeader& h) {
  if (in.empty()) return 0;
  const uint8_t kind = static_cast<uint8_t>(in[0]);
  if (kind == kJointsKey) {
    if (in.size() < 8) return 0;
    h.delta = false;
    h.ticks = 0;
    h.check = 0;
    h.joints = get_u16(in.data() + 1);
    std::memcpy(&h.step, in.data() + 3, 4);
    if (!std::isnormal(h.step) || h.step < 0.0f) return 0;
    return 7;
  }
  if (kind != kJointsDelta) return 0;
  uint64_t ticks = 0;  // 64 bits: a 5-byte varint's top bits must not wrap away unseen
  size_t i = 1;
  for (int shift = 0;; shift += 7) {
    if (i >= in.size() || shift > 28) return 0;
    const uint8_t b = static_cast<uint8_t>(in[i++]);
    ticks |= static_cast<uint64_t>(b & 0x7f) << shift;
    if (!(b & 0x80)) {
      if (b == 0 && shift > 0) return 0;  // not minimal
      break;
    }
  }
  if (ticks == 0 || ticks > kMaxJointsDeltaTicks || in.size() < i + 2) return 0;
  h.delta = true;
  h.ticks = static_cast<uint32_t>(ticks);
  h.check = get_u16(in.data() + i);
  h.joints = 0;
  h.step = 0.0f;
  return i + 2;
}
}  // namespace

bool read_joints_record_header(std::string_view in, JointsRecordHeader& out) { return parse_header(in, out) != 0; }

namespace {
// The record's codes, joint by joint, to `sink(j, code)`; n is the receiver's joint count.
template <class Sink>
JointsDecode decode_records(std::string_view in, std::span<const JointCode> baseline, float baseline_step, size_t n,
                            float& step, Sink&& sink) {
  JointsRecordHeader h;
  const size_t head = parse_header(in, h);
  if (head == 0 || in.size() < head + 1) return JointsDecode::kMalformed;
  if (h.delta) {
    if (baseline.empty()) return JointsDecode::kNoBaseline;
    if (baseline.size() != n) return JointsDecode::kCountMismatch;
    if (joint_codes_check(baseline, baseline_step) != h.check) return JointsDecode::kBaselineMismatch;
    step = baseline_step;
  } else {
    if (static_cast<size_t>(h.joints) != n) return JointsDecode::kCountMismatch;
    step = h.step;
  }
  const uint8_t orders = static_cast<uint8_t>(in[head]);
  const int kr = orders & 0xf, kt = orders >> 4;
  if (kr > kMaxRotationOrder) return JointsDecode::kMalformed;
  BitReader r(in.substr(head + 1));
  for (size_t j = 0; j < n; ++j) {
    const JointCode ref = h.delta ? baseline[j] : kKeyReference;  // a copy: the sink may overwrite baseline[j]
    uint32_t changed_bit = 0;
    if (!r.get(1, changed_bit)) return JointsDecode::kMalformed;
    if (!changed_bit) {
      sink(j, ref);
      continue;
    }
    uint32_t raw = 0, sent = 0;
    if (!r.get(1, raw)) return JointsDecode::kMalformed;
    uint32_t rotation = 0;
    if (raw) {
      if (!r.get(static_cast<int>(kRawRotationBits), rotation)) return JointsDecode::kMalformed;
    } else {
      rotation = largest_of(ref.rotation);
      for (int i = 0; i < 3; ++i) {
        uint64_t v = 0;
        if (!get_eg(r, kr, v)) return JointsDecode::kMalformed;
        const int64_t q = static_cast<int64_t>(code_of(ref.rotation, i)) + unzigzag(v);
        if (q < 0 || q > static_cast<int64_t>(kRotationMax)) return JointsDecode::kMalformed;
        rotation |= static_cast<uint32_t>(q) << (2 + i * kRotationBits);
      }
    }
    if (!r.get(1, sent)) return JointsDecode::kMalformed;
    JointCode c;
    c.rotation = rotation | (sent ? kJointSentBit : 0u);
    if (sent) {
      for (int i = 0; i < 3; ++i) {
        uint64_t v = 0;
        if (!get_eg(r, kt, v)) return JointsDecode::kMalformed;
        const int64_t t = static_cast<int64_t>(ref.t[i]) + unzigzag(v);
        if (t < -kMaxTranslationCode || t > kMaxTranslationCode) return JointsDecode::kMalformed;
        c.t[i] = static_cast<int32_t>(t);
      }
    }
    sink(j, c);
  }
  // Only the last byte's padding may remain, and it is zero.
  if (r.remaining_bytes() != 0 || r.pending_bits() != 0) return JointsDecode::kMalformed;
  return JointsDecode::kOk;
}

Transform joint_of_code(const JointCode& c, float step, const Transform* bind) {
  Transform t;
  const uint32_t kept[3] = {code_of(c.rotation, 0), code_of(c.rotation, 1), code_of(c.rotation, 2)};
  t.rotation = rotation_of_codes(largest_of(c.rotation), kept);
  if (sent_of(c.rotation))
    t.translation =
        Vec3(static_cast<float>(c.t[0]) * step, static_cast<float>(c.t[1]) * step, static_cast<float>(c.t[2]) * step);
  else if (bind != nullptr) t.translation = bind->translation;
  return t;
}
}  // namespace

JointsDecode decode_joint_codes(std::string_view in, std::span<const JointCode> baseline, float baseline_step,
                                std::span<JointCode> out, float& step) {
  return decode_records(in, baseline, baseline_step, out.size(), step,
                        [&](size_t j, const JointCode& c) { out[j] = c; });
}

JointsDecode decode_joints_key(std::string_view in, std::span<const Transform> bind_local, std::span<Transform> out) {
  JointsRecordHeader h;
  if (read_joints_record_header(in, h) && h.delta) return JointsDecode::kNoBaseline;
  float step = 0.0f;
  bool unbound = false;
  const JointsDecode d = decode_records(in, {}, 0.0f, out.size(), step, [&](size_t j, const JointCode& c) {
    const bool has_bind = j < bind_local.size();
    if (!sent_of(c.rotation) && !has_bind) unbound = true;
    out[j] = joint_of_code(c, step, has_bind ? &bind_local[j] : nullptr);
  });
  if (d == JointsDecode::kOk && unbound) return JointsDecode::kMalformed;
  return d;
}

}  // namespace guff::net
