// libFuzzer entry point: parse_mesh on arbitrary bytes must never crash, hang, read out of
// bounds or allocate more than the input can describe.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "guff/md5/md5.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = guff::md5::parse_mesh(text, "fuzz.md5mesh");
  if (r.ok()) {
    // What the parser promises about a successful result (md5.h); a broken promise aborts.
    const guff::md5::MeshFile& m = *r;
    const auto joints = static_cast<int>(m.joints.size());
    if (joints <= 0) __builtin_trap();
    for (int i = 0; i < joints; ++i) {
      const int p = m.joints[static_cast<std::size_t>(i)].parent;
      if (i == 0 ? p != -1 : (p < 0 || p >= i)) __builtin_trap();
    }
    for (const auto& part : m.meshes) {
      const auto nv = static_cast<int>(part.vertices.size());
      const auto nw = static_cast<long long>(part.weights.size());
      for (const auto& v : part.vertices) {
        if (v.weight_count < 1 || v.weight_start < 0 || static_cast<long long>(v.weight_start) + v.weight_count > nw) {
          __builtin_trap();
        }
      }
      for (const auto& t : part.triangles) {
        for (const int c : t) {
          if (c < 0 || c >= nv) __builtin_trap();
        }
      }
      for (const auto& w : part.weights) {
        if (w.joint < 0 || w.joint >= joints) __builtin_trap();
      }
    }
  } else if (r.error().message.empty()) {
    __builtin_trap();
  }
  return 0;
}
