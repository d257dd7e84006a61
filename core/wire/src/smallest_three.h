#pragma once
// Smallest-three rotations on the 9-bit grid, shared by POSE_JOINTS_QUANTIZED and
// POSE_JOINTS_QUANTIZED_DELTA (docs/wire-format.md "Rotation grid" and "What guff's encoder does").
// Private to guff::wire.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "guff/base/math.h"
#include "guff/wire/pose_codec.h"

namespace guff::net {

inline constexpr float kInvSqrt2 = 0.70710678118654752f;
inline constexpr uint32_t kRotationMax = (1u << kRotationBits) - 1u;

inline float dequantize_unit(uint32_t q, float lo, float hi, uint32_t steps) {
  return lo + (hi - lo) * static_cast<float>(q) / static_cast<float>(steps);
}

// Smallest-three rotation: returns the 2 + 3 * kRotationBits bits (index of the dropped component,
// then the three others in x y z w order). The rotation is normalised first (a zero or non-finite
// one is sent as the identity) and flipped so that the dropped component is >= 0, which the decoder
// rebuilds as +sqrt(1 - sum of squares). An error d in the kept components a moves the rebuilt one
// by -(a . d) / c, so the rebuilt rotation's first-order error is |d|^2 + (a . d)^2 / c^2. Each kept
// component is rounded; where that error is large, the encoder takes the best of the 8 combinations
// of neighbouring codes instead. Rounding alone can be 1.7 times worse (0.55 degrees against 0.32;
// docs/wire-format.md "Error bounds"). No division on the common path: this runs once per joint of
// every encoded pose.
// (0.9 s)^2 with s = sqrt2 / 511 the grid step: the first-order squared error above which the
// encoder searches the 8 neighbouring combinations.
inline constexpr float kSearchAbove = 0.81f * (2.0f * kInvSqrt2 / 511.0f) * (2.0f * kInvSqrt2 / 511.0f);

inline uint32_t rotation_word(const Quat& rotation) {
  float c[4] = {rotation.x, rotation.y, rotation.z, rotation.w};
  const float n2 = (c[0] * c[0] + c[1] * c[1]) + (c[2] * c[2] + c[3] * c[3]);
  if (!(n2 > 0.0f) || !std::isfinite(n2)) {
    c[0] = c[1] = c[2] = 0.0f;
    c[3] = 1.0f;
  } else if (std::fabs(n2 - 1.0f) > 0x1p-16f) {  // unit within 2^-17 (poses' are): left as is
    const float inv = 1.0f / std::sqrt(n2);
    for (float& v : c) v *= inv;
  }
  uint32_t largest = 0;
  for (uint32_t i = 1; i < 4; ++i)
    if (std::fabs(c[i]) > std::fabs(c[largest])) largest = i;
  const float sign = c[largest] < 0.0f ? -1.0f : 1.0f;
  const float big = std::fabs(c[largest]);  // >= 1/2 for a unit quaternion
  const float big2 = big * big;
  constexpr float scale = static_cast<float>(kRotationMax) / (2.0f * kInvSqrt2);
  constexpr float step = 2.0f * kInvSqrt2 / static_cast<float>(kRotationMax);
  // Costs are scaled by c^2 (same order, no division): c^2 |d|^2 + (a . d)^2.
  const auto cost = [big2](const float(&x)[3], const float(&e)[3]) {
    const float along = (x[0] * e[0] + x[1] * e[1]) + x[2] * e[2];
    return big2 * ((e[0] * e[0] + e[1] * e[1]) + e[2] * e[2]) + along * along;
  };
  static constexpr uint32_t kKept[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  float a[3], d[3];
  uint32_t code[3];
  for (uint32_t k = 0; k < 3; ++k) {
    a[k] = std::clamp(sign * c[kKept[largest][k]], -kInvSqrt2, kInvSqrt2);
    code[k] = std::min(static_cast<uint32_t>((a[k] + kInvSqrt2) * scale + 0.5f), kRotationMax);
    d[k] = (static_cast<float>(code[k]) * step - kInvSqrt2) - a[k];  // first order: no exact decode
  }
  // Rounding each component is good enough (within 0.9 of the worst case's first-order error) for
  // most rotations, the small ones joints mostly have; only the others pay for the search.
  if (cost(a, d) > kSearchAbove * big2) {
    uint32_t lo_code[3];
    float lo[3];
    for (uint32_t k = 0; k < 3; ++k) {
      lo_code[k] = std::min(static_cast<uint32_t>((a[k] + kInvSqrt2) * scale), kRotationMax - 1u);
      lo[k] = (static_cast<float>(lo_code[k]) * step - kInvSqrt2) - a[k];
    }
    float best_cost = INFINITY;
    for (uint32_t m = 0; m < 8; ++m) {
      const float dm[3] = {lo[0] + ((m & 1u) ? step : 0.0f), lo[1] + ((m & 2u) ? step : 0.0f),
                           lo[2] + ((m & 4u) ? step : 0.0f)};
      const float cm = cost(a, dm);
      if (cm < best_cost) {
        best_cost = cm;
        for (uint32_t k = 0; k < 3; ++k) code[k] = lo_code[k] + ((m >> k) & 1u);
      }
    }
  }
  uint32_t word = largest;
  for (uint32_t k = 0; k < 3; ++k) word |= code[k] << (2 + k * kRotationBits);
  return word;
}

// The rotation of a smallest-three word's parts: `largest` (0..3) and the three kept codes in
// index order. Spelled out (not glm::normalize) so that every decoder can reproduce the bits: the
// length is sqrt(((x*x + y*y) + z*z) + w*w), each component divided by it.
inline Quat rotation_of_codes(uint32_t largest, const uint32_t (&codes)[3]) {
  float c[4] = {0, 0, 0, 0};
  float sum = 0.0f;
  for (uint32_t i = 0, k = 0; i < 4; ++i) {
    if (i == largest) continue;
    c[i] = dequantize_unit(codes[k++], -kInvSqrt2, kInvSqrt2, kRotationMax);
    sum += c[i] * c[i];
  }
  c[largest] = std::sqrt(std::max(0.0f, 1.0f - sum));
  const float len = std::sqrt(((c[0] * c[0] + c[1] * c[1]) + c[2] * c[2]) + c[3] * c[3]);
  return Quat(c[3] / len, c[0] / len, c[1] / len, c[2] / len);
}

}  // namespace guff::net
