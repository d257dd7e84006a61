// The compact header record (guff/wire/header_codec.h; docs/wire-format.md "Compact header").
#include "guff/wire/header_codec.h"

#include <bit>

namespace guff::net {
namespace {

void put_varint(std::string& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t v) { return static_cast<int64_t>(v >> 1) ^ -static_cast<int64_t>(v & 1); }

// Minimal unsigned LEB128 of at most `max_bits` bits.
struct Reader {
  std::string_view in;
  size_t at = 0;
  bool ok = true;

  uint64_t varint(int max_bits) {
    const int max_bytes = (max_bits + 6) / 7;
    uint64_t v = 0;
    for (int i = 0; i < max_bytes; ++i) {
      if (at >= in.size()) return ok = false, 0;
      const uint8_t b = static_cast<uint8_t>(in[at++]);
      if (i == 9 && (b & 0x7e) != 0) return ok = false, 0;  // a 64-bit varint's 10th byte holds bit 63 only
      v |= uint64_t(b & 0x7f) << (7 * i);
      if ((b & 0x80) == 0) {
        if (i > 0 && b == 0) return ok = false, 0;                        // overlong
        if (max_bits < 64 && (v >> max_bits) != 0) return ok = false, 0;  // out of range
        return v;
      }
    }
    return ok = false, 0;
  }
};

// The predicted bits of a float field: the reference's bits plus ticks x its rate (wrapping).
uint64_t predict_wide(const HeaderBaseline& r, int i, uint32_t ticks) {
  return r.value.wide[i] + static_cast<uint64_t>(r.wide_rate[i]) * ticks;
}
uint32_t predict_narrow(const HeaderBaseline& r, int i, uint32_t ticks) {
  return r.value.narrow[i] + static_cast<uint32_t>(r.narrow_rate[i]) * ticks;
}

// The rates a delta of `ticks` establishes from reference r to value v (absolute: ticks 0, all 0).
void set_rates(const CharacterHeader& v, const HeaderBaseline& r, uint32_t ticks, HeaderBaseline& out) {
  for (int i = 0; i < kHeaderWide; ++i)
    out.wide_rate[i] = ticks == 0 ? 0 : static_cast<int64_t>(v.wide[i] - r.value.wide[i]) / int64_t{ticks};
  for (int i = 0; i < kHeaderNarrow; ++i)
    out.narrow_rate[i] =
        ticks == 0 ? 0
                   : static_cast<int32_t>(static_cast<int64_t>(static_cast<int32_t>(v.narrow[i] - r.value.narrow[i])) /
                                          int64_t{ticks});
}

const HeaderBaseline& defaults() {
  static const HeaderBaseline d{};
  return d;
}

}  // namespace

// ---- CharacterFrame <-> CharacterHeader --------------------------------------------------------

PositionPool::~PositionPool() {
  for (guff::v1::Vec3* p : free_) delete p;
}

void PositionPool::take(guff::v1::CharacterFrame& c) {
  if (!c.has_position()) return;
  free_.push_back(c.unsafe_arena_release_position());
}

void PositionPool::give(guff::v1::CharacterFrame& c) {
  if (c.has_position()) return;
  if (free_.empty()) {
    c.mutable_position();
    return;
  }
  guff::v1::Vec3* p = free_.back();
  free_.pop_back();
  p->Clear();
  c.unsafe_arena_set_allocated_position(p);
}

CharacterHeader header_of(const guff::v1::CharacterFrame& c) {
  CharacterHeader h;
  h.wide[0] = std::bit_cast<uint64_t>(c.clock());
  h.wide[1] = std::bit_cast<uint64_t>(c.frame());
  h.narrow[0] = std::bit_cast<uint32_t>(c.position().x());
  h.narrow[1] = std::bit_cast<uint32_t>(c.position().y());
  h.narrow[2] = std::bit_cast<uint32_t>(c.position().z());
  h.narrow[3] = std::bit_cast<uint32_t>(c.heading());
  h.narrow[4] = std::bit_cast<uint32_t>(c.blend_weight());
  h.index[0] = c.state_index();
  h.index[1] = c.sequence_index();
  h.index[2] = static_cast<uint32_t>(c.following_index()) + 1u;
  h.index[3] = c.type_index();
  h.index[4] = static_cast<uint32_t>(c.format());
  return h;
}

void apply_header(const CharacterHeader& h, guff::v1::CharacterFrame& c, PositionPool& pool) {
  c.set_clock(std::bit_cast<double>(h.wide[0]));
  c.set_frame(std::bit_cast<double>(h.wide[1]));
  pool.give(c);
  guff::v1::Vec3* p = c.mutable_position();
  p->set_x(std::bit_cast<float>(h.narrow[0]));
  p->set_y(std::bit_cast<float>(h.narrow[1]));
  p->set_z(std::bit_cast<float>(h.narrow[2]));
  c.set_heading(std::bit_cast<float>(h.narrow[3]));
  c.set_blend_weight(std::bit_cast<float>(h.narrow[4]));
  c.set_state_index(h.index[0]);
  c.set_sequence_index(h.index[1]);
  c.set_following_index(static_cast<int32_t>(h.index[2] - 1u));
  c.set_type_index(h.index[3]);
  // An enum value this build does not name is kept as the number (proto3 open enums).
  c.set_format(static_cast<guff::v1::PoseFormat>(h.index[4]));
}

void clear_header_fields(guff::v1::CharacterFrame& c) {
  c.set_clock(0.0);
  c.set_frame(0.0);
  c.set_heading(0.0f);
  c.set_blend_weight(0.0f);
  c.set_state_index(0);
  c.set_sequence_index(0);
  c.set_following_index(0);
  c.set_type_index(0);
  c.set_format(guff::v1::POSE_NONE);
}

// ---- the record ------------------------------------------------------------------------------------

void encode_header(const CharacterHeader& h, const HeaderBaseline* base, uint32_t ticks, std::string& out,
                   HeaderBaseline& next) {
  if (base == nullptr || ticks == 0) {
    base = &defaults();
    ticks = 0;
  }
  const HeaderBaseline& r = *base;
  uint64_t wide[kHeaderWide];
  uint32_t narrow[kHeaderNarrow];
  uint32_t mask = 0;
  for (int i = 0; i < kHeaderWide; ++i) {
    wide[i] = h.wide[i] - predict_wide(r, i, ticks);
    if (wide[i] != 0) mask |= 1u << i;
  }
  for (int i = 0; i < kHeaderNarrow; ++i) {
    narrow[i] = h.narrow[i] - predict_narrow(r, i, ticks);
    if (narrow[i] != 0) mask |= 1u << (kHeaderWide + i);
  }
  for (int i = 0; i < kHeaderIndices; ++i)
    if (h.index[i] != r.value.index[i]) mask |= 1u << (kHeaderWide + kHeaderNarrow + i);
  put_varint(out, ticks);
  put_varint(out, mask);
  for (int i = 0; i < kHeaderWide; ++i)
    if (mask & (1u << i)) put_varint(out, zigzag(static_cast<int64_t>(wide[i])));
  for (int i = 0; i < kHeaderNarrow; ++i)
    if (mask & (1u << (kHeaderWide + i))) put_varint(out, zigzag(static_cast<int32_t>(narrow[i])));
  for (int i = 0; i < kHeaderIndices; ++i)
    if (mask & (1u << (kHeaderWide + kHeaderNarrow + i))) put_varint(out, h.index[i]);
  HeaderBaseline n;
  n.value = h;
  set_rates(h, r, ticks, n);
  next = n;
}

const char* to_string(HeaderDecode d) {
  switch (d) {
    case HeaderDecode::kOk: return "ok";
    case HeaderDecode::kMalformed: return "malformed compact header";
    case HeaderDecode::kNoBaseline: return "compact header delta without its baseline";
  }
  return "?";
}

bool read_header_ticks(std::string_view in, uint32_t& ticks) {
  Reader rd{in};
  const uint64_t t = rd.varint(32);
  if (!rd.ok) return false;
  ticks = static_cast<uint32_t>(t);
  return true;
}

HeaderDecode decode_header(std::string_view in, const HeaderBaseline* base, HeaderBaseline& out) {
  Reader rd{in};
  const uint32_t ticks = static_cast<uint32_t>(rd.varint(32));
  const uint32_t mask = static_cast<uint32_t>(rd.varint(32));
  if (!rd.ok || (mask >> kHeaderFields) != 0) return HeaderDecode::kMalformed;
  if (ticks != 0 && base == nullptr) return HeaderDecode::kNoBaseline;
  const HeaderBaseline& r = ticks == 0 ? defaults() : *base;
  CharacterHeader h = r.value;
  for (int i = 0; i < kHeaderWide; ++i) {
    uint64_t residual = 0;
    if (mask & (1u << i)) {
      const uint64_t z = rd.varint(64);
      if (z == 0) rd.ok = false;
      residual = static_cast<uint64_t>(unzigzag(z));
    }
    h.wide[i] = predict_wide(r, i, ticks) + residual;
  }
  for (int i = 0; i < kHeaderNarrow; ++i) {
    uint32_t residual = 0;
    if (mask & (1u << (kHeaderWide + i))) {
      const uint64_t z = rd.varint(32);
      if (z == 0) rd.ok = false;
      residual = static_cast<uint32_t>(unzigzag(z));
    }
    h.narrow[i] = predict_narrow(r, i, ticks) + residual;
  }
  for (int i = 0; i < kHeaderIndices; ++i) {
    if ((mask & (1u << (kHeaderWide + kHeaderNarrow + i))) == 0) continue;
    const uint32_t v = static_cast<uint32_t>(rd.varint(32));
    if (v == r.value.index[i]) rd.ok = false;  // present must differ from the reference
    h.index[i] = v;
  }
  if (!rd.ok || rd.at != in.size()) return HeaderDecode::kMalformed;
  HeaderBaseline n;
  n.value = h;
  set_rates(h, r, ticks, n);
  out = n;
  return HeaderDecode::kOk;
}

}  // namespace guff::net
