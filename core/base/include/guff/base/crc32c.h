#pragma once
// CRC-32C (Castagnoli: reflected polynomial 0x82F63B78, initial value and final xor 0xFFFFFFFF),
// the checksum of iSCSI, ext4 and SCTP; its published check value is crc32c("123456789") =
// 0xE3069283. Table-driven in software (slicing by 8: eight 256-entry tables, 8 KiB, built at
// compile time), about 1-2 GB/s; no CPU-specific instructions, so every build gives the same
// results. Pure functions: safe from any thread.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace guff {

// The CRC-32C of `bytes`. To checksum data in pieces, pass the previous result as `crc`:
// crc32c(b, crc32c(a)) == crc32c(a + b). crc32c({}) == 0.
uint32_t crc32c(std::span<const uint8_t> bytes, uint32_t crc = 0);
inline uint32_t crc32c(std::string_view text, uint32_t crc = 0) {
  return crc32c(std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()), crc);
}

}  // namespace guff
