// CRC-32C (guff/base/crc32c.h) against its published check value and a bit-at-a-time reference.
#include "guff/base/crc32c.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace guff::test {
namespace {

// The definition, one bit at a time (reflected 0x82F63B78, init and final xor 0xFFFFFFFF).
uint32_t reference(const std::vector<uint8_t>& bytes) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
  }
  return ~c;
}

TEST(Crc32c, PublishedCheckValue) {
  EXPECT_EQ(crc32c(std::string_view("123456789")), 0xE3069283u);
  EXPECT_EQ(crc32c(std::string_view("")), 0u);
  // RFC 3720 (iSCSI) B.4: 32 bytes of zeros, of 0xFF, and 0..31 ascending.
  EXPECT_EQ(crc32c(std::vector<uint8_t>(32, 0x00)), 0x8A9136AAu);
  EXPECT_EQ(crc32c(std::vector<uint8_t>(32, 0xFF)), 0x62A8AB43u);
  std::vector<uint8_t> ascending(32);
  for (size_t i = 0; i < 32; ++i) ascending[i] = static_cast<uint8_t>(i);
  EXPECT_EQ(crc32c(ascending), 0x46DD794Eu);
}

TEST(Crc32c, MatchesTheBitwiseDefinitionAtEveryLengthAndInPieces) {
  std::vector<uint8_t> data(1000);
  uint32_t x = 12345;
  for (uint8_t& b : data) b = static_cast<uint8_t>((x = x * 1103515245u + 12345u) >> 24);
  for (size_t n = 0; n <= 70; ++n) {
    const std::vector<uint8_t> part(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(n));
    ASSERT_EQ(crc32c(part), reference(part)) << n;
  }
  EXPECT_EQ(crc32c(data), reference(data));
  for (size_t cut : {0u, 1u, 7u, 8u, 9u, 500u, 999u, 1000u})
    EXPECT_EQ(crc32c(std::span(data).subspan(cut), crc32c(std::span(data).first(cut))), crc32c(data)) << cut;
}

}  // namespace
}  // namespace guff::test
