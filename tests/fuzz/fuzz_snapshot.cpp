// libFuzzer entry point: the world snapshot loader (World::load_snapshot_bytes, versions 2, 3
// and 4) into a World with the sample soldier registered. Never a crash, a hang, an out-of-bounds
// read or an allocation the input cannot describe; every error has a message. Random bytes
// rarely pass version 4's checksums, so each input is also loaded resealed (its section and file
// checksums recomputed), which lets the fuzzer reach the record checks behind them. A snapshot
// that loads saves again as bytes that load, and saving those gives the same bytes (canonical).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "guff/base/crc32c.h"
#include "guff/config/character_type.h"
#include "guff/sample/soldier.h"
#include "guff/world/world.h"

namespace {

guff::world::World& world() {
  static guff::world::World* w = [] {
    auto* made = new guff::world::World;
    auto type = guff::config::sample_character_type(guff::sample::make_soldier());
    if (!type.ok() || !made->add_type(*type).ok()) __builtin_trap();
    return made;
  }();
  return *w;
}

uint32_t u32(const std::vector<uint8_t>& b, size_t at) {
  return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 | uint32_t(b[at + 3]) << 24;
}
void put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (size_t i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Recomputes the checksums of a version 4 layout (docs/processing.md "Snapshot format") as far as
// its framing holds; false when it is not one.
bool reseal(std::vector<uint8_t>& b) {
  if (b.size() < 20 || u32(b, 8) != 4) return false;
  const size_t trailer = b.size() - 4;
  size_t at = 16;
  for (uint32_t k = 0, n = u32(b, 12); k < n && n <= 64; ++k) {
    if (trailer - at < 16) return false;
    const uint64_t length = uint64_t(u32(b, at + 8)) | uint64_t(u32(b, at + 12)) << 32;
    if (length > trailer - at - 16) return false;
    put32(b, at + 4, guff::crc32c(std::span(b).subspan(at + 16, size_t(length))));
    at += 16 + size_t(length);
  }
  put32(b, trailer, guff::crc32c(std::span(b).first(trailer)));
  return true;
}

void load(const std::vector<uint8_t>& bytes) {
  guff::world::World& w = world();
  const auto r = w.load_snapshot_bytes(bytes);
  if (!r.ok()) {
    if (r.error().message.empty()) __builtin_trap();
    return;
  }
  const std::vector<uint8_t> saved = w.save_snapshot_bytes();
  if (!w.load_snapshot_bytes(saved).ok() || w.save_snapshot_bytes() != saved) __builtin_trap();
  w.tick(1.0 / 60.0);  // a loaded world must tick
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  load(bytes);
  if (reseal(bytes)) load(bytes);
  return 0;
}
