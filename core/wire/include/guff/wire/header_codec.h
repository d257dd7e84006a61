#pragma once
// The compact header (CharacterFrame.header; docs/wire-format.md "Compact header"): a character's
// header fields — clock, frame, position, heading, blend weight, the FSM state, sequence, following
// sequence, type and format — coded losslessly against the same character's header in an earlier
// frame the receiver holds (its baseline), or against the defaults.
//
// Layout: varint ticks (0: absolute; n: against the header of the frame n world ticks before),
// varint mask (HeaderField bits), then each present field in bit order. A float field carries the
// zigzag varint of its residual: its bits minus the predicted bits, modulo 2^32 (f32) or 2^64 (f64).
// The prediction is the reference's bits plus ticks x the reference's rate for that field (ulps
// per tick); an index field carries its value as a varint. A field is present exactly when its
// residual is not zero (an index: when it differs from the reference's), so every header has one
// encoding per reference, and decode(encode(h)) == h bit for bit.
//
// The reference of an absolute record is the default header (zeros, following_index -1) with rates
// 0. After a delta of n ticks the new rates are (bits(value) - bits(reference value)) / n, as a
// signed residual rounded toward zero; after an absolute record they are 0. Both ends keep the
// value and the rates (HeaderBaseline) of each frame as the next records' references.
//
// Encoders append; decoders never read outside `in` and allocate nothing.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "guff/v1/guff.pb.h"

namespace guff::net {

enum HeaderField : uint32_t {
  kHeaderClock = 1u << 0,        // f64 residual
  kHeaderFrame = 1u << 1,        // f64 residual
  kHeaderX = 1u << 2,            // f32 residual: position.x
  kHeaderY = 1u << 3,            // f32 residual: position.y
  kHeaderZ = 1u << 4,            // f32 residual: position.z
  kHeaderHeading = 1u << 5,      // f32 residual
  kHeaderBlendWeight = 1u << 6,  // f32 residual
  kHeaderState = 1u << 7,        // varint state_index
  kHeaderSequence = 1u << 8,     // varint sequence_index
  kHeaderFollowing = 1u << 9,    // varint following_index + 1 (modulo 2^32: -1 is 0)
  kHeaderType = 1u << 10,        // varint type_index
  kHeaderFormat = 1u << 11,      // varint format
};
inline constexpr uint32_t kHeaderFields = 12;
inline constexpr int kHeaderWide = 2;     // clock, frame
inline constexpr int kHeaderNarrow = 5;   // x, y, z, heading, blend_weight
inline constexpr int kHeaderIndices = 5;  // state, sequence, following + 1, type, format

// The header fields as bits: what the codec predicts and compares.
struct CharacterHeader {
  uint64_t wide[kHeaderWide] = {0, 0};               // the f64 fields' bits
  uint32_t narrow[kHeaderNarrow] = {0, 0, 0, 0, 0};  // the f32 fields' bits
  uint32_t index[kHeaderIndices] = {0, 0, 0, 0, 0};  // following is stored + 1
};

// A frame's header of one character as both ends keep it: the value, and the rates its record
// established (the next delta's prediction per tick).
struct HeaderBaseline {
  CharacterHeader value;
  int64_t wide_rate[kHeaderWide] = {0, 0};
  int32_t narrow_rate[kHeaderNarrow] = {0, 0, 0, 0, 0};
};

// Position sub-messages kept for reuse: protobuf frees a CharacterFrame's position when it is
// cleared, so a header made absent and later restored would allocate one each time. Not
// synchronised.
class PositionPool {
 public:
  PositionPool() = default;
  PositionPool(const PositionPool&) = delete;
  PositionPool& operator=(const PositionPool&) = delete;
  ~PositionPool();
  // Takes c's position (if any) into the pool; c then has none.
  void take(guff::v1::CharacterFrame& c);
  // Gives c a position (zero) from the pool when it has none; allocates only when the pool is empty.
  void give(guff::v1::CharacterFrame& c);
  size_t size() const { return free_.size(); }

 private:
  std::vector<guff::v1::Vec3*> free_;
};

// CharacterFrame fields 2-9, 11, 12 <-> CharacterHeader.
CharacterHeader header_of(const guff::v1::CharacterFrame& c);
// Sets those fields of `c` (its position from `pool` if it has none).
void apply_header(const CharacterHeader& h, guff::v1::CharacterFrame& c, PositionPool& pool);
// Sets them to their defaults, so that they are absent on the wire, except the position, which the
// caller takes away itself (PositionPool::take, or its own unsafe_arena_release_position).
void clear_header_fields(guff::v1::CharacterFrame& c);

// Appends the record of `h`: against `base` taken `ticks` ticks before (ticks >= 1), or absolute
// when base is null or ticks is 0. `next` becomes the baseline this record establishes.
void encode_header(const CharacterHeader& h, const HeaderBaseline* base, uint32_t ticks, std::string& out,
                   HeaderBaseline& next);

enum class HeaderDecode : uint8_t {
  kOk = 0,
  kMalformed,   // not the layout: truncated, trailing bytes, an overlong varint, an unknown or empty field
  kNoBaseline,  // a delta and no baseline given
};
const char* to_string(HeaderDecode d);

// The ticks a record names (0: absolute). False when it does not start with a varint.
bool read_header_ticks(std::string_view in, uint32_t& ticks);
// Decodes a record against `base` (the baseline `ticks` ticks back; ignored for an absolute record,
// may alias out). On an error `out` is unchanged.
HeaderDecode decode_header(std::string_view in, const HeaderBaseline* base, HeaderBaseline& out);

}  // namespace guff::net
