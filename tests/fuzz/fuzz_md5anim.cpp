// libFuzzer entry point: parse_anim on arbitrary bytes must never crash, hang, read out of
// bounds or allocate more than the input can describe.

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "guff/md5/md5.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = guff::md5::parse_anim(text, "fuzz.md5anim");
  if (r.ok()) {
    // What the parser promises about a successful result (md5.h); a broken promise aborts.
    const guff::md5::AnimFile& a = *r;
    const int nj = static_cast<int>(a.hierarchy.size());
    const int nc = a.num_animated_components;
    if (nj <= 0 || a.num_frames <= 0 || a.frame_rate <= 0 || nc < 0 || nc > 6 * nj) {
      __builtin_trap();
    }
    if (a.bounds.size() != static_cast<std::size_t>(a.num_frames) ||
        a.baseframe.size() != static_cast<std::size_t>(nj) ||
        a.components.size() != static_cast<std::size_t>(a.num_frames) * static_cast<std::size_t>(nc)) {
      __builtin_trap();
    }
    for (int i = 0; i < nj; ++i) {
      const auto& j = a.hierarchy[static_cast<std::size_t>(i)];
      if (i == 0 ? j.parent != -1 : (j.parent < 0 || j.parent >= i)) __builtin_trap();
      if (j.flags < 0 || j.flags > 63) __builtin_trap();
      const int used = std::popcount(static_cast<unsigned>(j.flags));
      if (used > 0 && (j.start < 0 || static_cast<long long>(j.start) + used > nc)) __builtin_trap();
    }
    for (const float f : a.components) {
      if (!std::isfinite(f)) __builtin_trap();
    }
  } else if (r.error().message.empty()) {
    __builtin_trap();
  }
  return 0;
}
