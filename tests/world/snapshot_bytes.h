#pragma once
// Snapshot bytes for the tests that edit records in place (docs/processing.md "Snapshot format"):
// version 4 wraps the version 3 records in checksummed sections, so an edited v4 file fails its
// checksum before any record is checked. The record checks are shared by both versions; tests of
// them edit the version 3 form of the same snapshot (which has no checksum), or reseal an edited
// v4 file.

#include <cstdint>
#include <span>
#include <vector>

#include "guff/base/crc32c.h"

namespace guff::test {

inline uint32_t snapshot_u32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v |= uint32_t(b[at + i]) << (8 * i);
  return v;
}
inline uint64_t snapshot_u64(const std::vector<uint8_t>& b, size_t at) {
  uint64_t v = 0;
  for (size_t i = 0; i < 8; ++i) v |= uint64_t(b[at + i]) << (8 * i);
  return v;
}
inline void snapshot_put_u32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (size_t i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Version 4 framing: magic 8, u32 version, u32 section count, sections (u32 kind, u32 CRC-32C,
// u64 length, payload), u32 CRC-32C of everything before it.
struct SnapshotSection {
  size_t header = 0, begin = 0, end = 0;
};
inline std::vector<SnapshotSection> snapshot_sections(const std::vector<uint8_t>& v4) {
  std::vector<SnapshotSection> out;
  size_t at = 16;
  for (uint32_t k = 0, n = snapshot_u32(v4, 12); k < n; ++k) {
    SnapshotSection s{at, at + 16, at + 16 + size_t(snapshot_u64(v4, at + 8))};
    out.push_back(s);
    at = s.end;
  }
  return out;
}

// The same records as a version 3 file (what a version 3 build wrote).
inline std::vector<uint8_t> as_version3(const std::vector<uint8_t>& v4) {
  std::vector<uint8_t> v3(v4.begin(), v4.begin() + 12);
  v3[8] = 3;
  for (const SnapshotSection& s : snapshot_sections(v4))
    v3.insert(v3.end(), v4.begin() + static_cast<std::ptrdiff_t>(s.begin),
              v4.begin() + static_cast<std::ptrdiff_t>(s.end));
  return v3;
}

// Recomputes every checksum of a version 4 file whose payload bytes a test changed.
inline void reseal(std::vector<uint8_t>& v4) {
  for (const SnapshotSection& s : snapshot_sections(v4))
    snapshot_put_u32(v4, s.header + 4, crc32c(std::span(v4).subspan(s.begin, s.end - s.begin)));
  snapshot_put_u32(v4, v4.size() - 4, crc32c(std::span(v4).first(v4.size() - 4)));
}

}  // namespace guff::test
