#pragma once
// LSB-first bit streams (docs/wire-format.md "Bit order"): bits fill each byte from its least
// significant end; a k-bit field's least significant bit comes first. Private to guff::wire.

#include <cstdint>
#include <string>
#include <string_view>

namespace guff::net {

// Little-endian bit stream: bits fill each byte from its least significant end.
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  // bits <= 32
  void put(uint32_t value, int bits) {
    acc_ |= static_cast<uint64_t>(value & ((1ull << bits) - 1ull)) << count_;
    count_ += bits;
    while (count_ >= 8) {
      out_.push_back(static_cast<char>(acc_ & 0xff));
      acc_ >>= 8;
      count_ -= 8;
    }
  }
  void flush() {
    if (count_ > 0) out_.push_back(static_cast<char>(acc_ & 0xff));
    acc_ = 0;
    count_ = 0;
  }

 private:
  std::string& out_;
  uint64_t acc_ = 0;
  int count_ = 0;
};

class BitReader {
 public:
  explicit BitReader(std::string_view in) : in_(in) {}
  // False once the stream is exhausted (the value is then 0).
  bool get(int bits, uint32_t& value) {
    while (count_ < bits) {
      if (pos_ >= in_.size()) return false;
      acc_ |= static_cast<uint64_t>(static_cast<uint8_t>(in_[pos_++])) << count_;
      count_ += 8;
    }
    value = static_cast<uint32_t>(acc_ & ((1ull << bits) - 1ull));
    acc_ >>= bits;
    count_ -= bits;
    return true;
  }
  size_t remaining_bytes() const { return in_.size() - pos_; }
  // The bits taken from the current byte but not yet read (the padding, once the stream ends).
  uint32_t pending_bits() const { return static_cast<uint32_t>(acc_); }

 private:
  std::string_view in_;
  size_t pos_ = 0;
  uint64_t acc_ = 0;
  int count_ = 0;
};


}  // namespace guff::net
