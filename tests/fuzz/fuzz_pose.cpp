// libFuzzer entry point: every pose decoder of guff/wire/pose_codec.h (the formats of
// CharacterFrame.pose; docs/wire-format.md) on arbitrary payloads. The first byte picks the
// decoder, the rest is the payload; the joint or vertex count is the one the payload's size or
// header implies (as a client would take it from ListTypes), or one off it. Never a crash or an
// out-of-bounds read; the float formats, which carry values as they are, re-encode to the same
// bytes; a quantized pose that decodes re-encodes and decodes again. Selector 0x83 set (low bits 3
// and bit 7) picks the compact header decoder (guff/wire/header_codec.h) instead: whatever decodes
// re-encodes to exactly the same bytes (one encoding per header and reference).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "guff/wire/header_codec.h"
#include "guff/wire/pose_codec.h"

namespace {

constexpr int kMaxCount = 1 << 16;

// The count to decode with: the payload's own (-1: malformed, then 1), nudged by `nudge`.
size_t count_of(int implied, uint8_t nudge) {
  const int n = implied < 0 ? 1 : implied + (nudge % 3) - 1;  // implied - 1 .. implied + 1
  return static_cast<size_t>(n < 0 ? 0 : n > kMaxCount ? kMaxCount : n);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const uint8_t select = data[0];
  const std::string_view in(reinterpret_cast<const char*>(data + 1), size - 1);
  const uint8_t nudge = static_cast<uint8_t>(select >> 2);
  if ((select & 0x83) == 0x83) {  // a compact header, against a baseline with rates
    guff::net::HeaderBaseline base;
    for (int i = 0; i < guff::net::kHeaderWide; ++i) {
      base.value.wide[i] = 0x405e000000000000ull + static_cast<uint64_t>(i);
      base.wide_rate[i] = (int64_t{1} << 45) - i;
    }
    for (int i = 0; i < guff::net::kHeaderNarrow; ++i) {
      base.value.narrow[i] = 0x439b2000u + static_cast<uint32_t>(i);
      base.narrow_rate[i] = 20480 - i;
    }
    for (int i = 0; i < guff::net::kHeaderIndices; ++i) base.value.index[i] = static_cast<uint32_t>(i);
    guff::net::HeaderBaseline out;
    if (guff::net::decode_header(in, &base, out) == guff::net::HeaderDecode::kOk) {
      uint32_t ticks = 0;
      if (!guff::net::read_header_ticks(in, ticks)) __builtin_trap();
      std::string again;
      guff::net::HeaderBaseline next;
      guff::net::encode_header(out.value, &base, ticks, again, next);
      if (again != in) __builtin_trap();
    }
    return 0;
  }
  switch (select & 3) {
    case 0: {  // POSE_LOCAL_F32 / POSE_MODEL_F32
      std::vector<guff::Transform> out(count_of(static_cast<int>(in.size() / 28), nudge));
      if (guff::net::decode_joints_f32(in, out)) {
        std::string again;
        guff::net::encode_joints_f32(out, again);
        if (again != in) __builtin_trap();
      }
      break;
    }
    case 1: {  // POSE_JOINTS_QUANTIZED
      // A joint takes at least 30 bits (flag, index, three codes): a header claiming more joints than
      // that is a mismatch the decoder must reject; a joint or two more than fit tests it without
      // sizing buffers by a hostile count.
      const size_t fit = in.size() * 8 / 30 + 2;
      const size_t n = std::min(count_of(guff::net::joints_in_quantized(in), nudge), fit);
      std::vector<guff::Transform> bind(n, guff::Transform{guff::Vec3(0.0f), guff::Quat(1.0f, 0.0f, 0.0f, 0.0f)});
      for (size_t j = 0; j < n; ++j) bind[j].translation = guff::Vec3(float(j), 1.0f, -2.0f);
      std::vector<guff::Transform> out(n);
      if (guff::net::decode_joints_quantized(in, bind, out)) {
        std::string again;
        guff::net::encode_joints_quantized(out, bind, again);
        std::vector<guff::Transform> twice(n);
        if (!guff::net::decode_joints_quantized(again, bind, twice)) __builtin_trap();
      }
      break;
    }
    case 2: {  // POSE_VERTICES_F32
      std::vector<guff::Vec3> out(count_of(guff::net::vertices_in_f32(in), nudge));
      if (guff::net::decode_vertices_f32(in, out)) {
        std::string again;
        guff::net::encode_vertices_f32(out, again);
        if (again != in) __builtin_trap();
      }
      break;
    }
    default: {  // POSE_VERTICES_Q16
      std::vector<guff::Vec3> out(count_of(guff::net::vertices_in_q16(in), nudge));
      (void)guff::net::decode_vertices_q16(in, out);
      break;
    }
  }
  return 0;
}
