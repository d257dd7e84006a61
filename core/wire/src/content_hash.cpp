#include "guff/wire/content_hash.h"

#include <bit>
#include <string>
#include <string_view>

namespace guff::wire {
namespace {

// FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3), fed the canonical stream.
class Fnv1a64 {
 public:
  void bytes(std::string_view b) {
    for (const char c : b) {
      h_ ^= static_cast<uint8_t>(c);
      h_ *= 0x100000001b3ull;
    }
  }
  void u32(uint32_t v) {
    const char b[4] = {static_cast<char>(v & 0xffu), static_cast<char>((v >> 8) & 0xffu),
                       static_cast<char>((v >> 16) & 0xffu), static_cast<char>(v >> 24)};
    bytes(std::string_view(b, 4));
  }
  void f32(float v) { u32(std::bit_cast<uint32_t>(v)); }
  void str(std::string_view b) {  // u32 length, then the bytes
    u32(static_cast<uint32_t>(b.size()));
    bytes(b);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

}  // namespace

uint64_t type_assets_hash(const guff::v1::TypeAssets& a) {
  Fnv1a64 h;
  h.bytes("guff.type-assets.v1");
  h.str(a.type());
  h.u32(a.num_joints());
  h.u32(a.num_vertices());
  h.u32(static_cast<uint32_t>(a.inverse_bind_size()));
  for (const float f : a.inverse_bind()) h.f32(f);
  h.f32(a.max_conversion_error());
  h.str(a.error_measured_over());
  h.u32(static_cast<uint32_t>(a.sections_size()));
  for (const guff::v1::TypeAssetsSection& s : a.sections()) {
    h.str(s.shader());
    h.str(s.name());
    h.u32(s.first_vertex());
    h.u32(s.num_vertices());
    h.u32(s.num_triangles());
    for (const std::string* b : {&s.positions(), &s.normals(), &s.uvs(), &s.triangles(), &s.joints(), &s.weights()})
      h.str(*b);
  }
  // Row 8 only in a reply that carries clips: a reply without them hashes as it always did.
  if (!a.clips().empty()) h.str(a.clips());
  return h.value();
}

}  // namespace guff::wire
