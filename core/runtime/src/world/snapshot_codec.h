#pragma once
// The canonical byte codec of world snapshots (versions 3 and 4, docs/processing.md "Snapshot format"): every
// record is written field by field, integers and IEEE-754 bit patterns in little-endian order, a
// bool as one byte 0/1, no padding. So a state has exactly one byte string (two snapshots of the
// same state are byte-identical, whatever the compiler's layout or the heap's old contents), and
// the reader checks every byte it consumes against the end of the input.
//
// Each record type lists its fields once, in `fields(codec, record)`, used by both directions.
// The static_asserts on sizeof() above the lists stop the build when a record gains a field, so a
// list cannot silently fall behind its struct.

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "guff/base/math.h"
#include "guff/behaviour/fsm.h"
#include "guff/playback/transition.h"
#include "guff/world/world.h"

namespace guff::world::snapshot {

// ---- the field lists ---------------------------------------------------------------------------
// The records that have a field list below, at the size their list was written for: a record that
// gains a field changes its size and stops the build here.
static_assert(sizeof(playback::Player) == 24, "playback::Player changed: update its snapshot fields");
static_assert(sizeof(playback::BlendParams) == 8, "playback::BlendParams changed: update its snapshot fields");
static_assert(sizeof(playback::Blend) == 40, "playback::Blend changed: update its snapshot fields");
static_assert(sizeof(playback::Animator) == 128, "playback::Animator changed: update its snapshot fields");
static_assert(sizeof(behaviour::FsmState) == 40, "behaviour::FsmState changed: update its snapshot fields");
static_assert(sizeof(Entity) == 20, "world::Entity changed: update its snapshot fields");
static_assert(sizeof(ShotResult) == 12, "world::ShotResult changed: update its snapshot fields");

template <class>
inline constexpr bool kNoFieldList = false;

// The one field list of each record type, in encoding order; T may be const (Writer) or not (Reader).
template <class C, class T>
void fields(C& c, T& r) {
  using R = std::remove_const_t<T>;
  if constexpr (std::is_same_v<R, Vec3>) c(r.x), c(r.y), c(r.z);
  else if constexpr (std::is_same_v<R, Quat>) c(r.x), c(r.y), c(r.z), c(r.w);
  else if constexpr (std::is_same_v<R, Aabb>) c(r.min), c(r.max);
  else if constexpr (std::is_same_v<R, Transform>) c(r.translation), c(r.rotation);
  else if constexpr (std::is_same_v<R, playback::Player>) c(r.sequence), c(r.cycles), c(r.frame), c(r.ended);
  else if constexpr (std::is_same_v<R, playback::BlendParams>)
    c(r.blend_frames), c(r.current_cycles), c(r.following_cycles), c(r.positioning), c(r.vertices);
  else if constexpr (std::is_same_v<R, playback::Blend>)
    c(r.active), c(r.frozen), c(r.params), c(r.elapsed), c(r.offset), c(r.transition);
  else if constexpr (std::is_same_v<R, playback::Animator>)
    c(r.current), c(r.following), c(r.blend), c(r.frozen_bounds), c(r.frozen_centre);
  else if constexpr (std::is_same_v<R, behaviour::FsmState>)
    c(r.state), c(r.life), c(r.custom_events), c(r.pending_hits), c(r.forced_state), c(r.dead), c(r.last_threat),
        c(r.state_tick);
  else if constexpr (std::is_same_v<R, Entity>) c(r.id), c(r.kind), c(r.position);
  else if constexpr (std::is_same_v<R, ShotResult>) c(r.shooter), c(r.hit), c(r.distance);
  else static_assert(kNoFieldList<R>, "this type has no snapshot field list");
}

// ---- the two directions ------------------------------------------------------------------------
template <class T>
concept Scalar = std::is_arithmetic_v<T> || std::is_enum_v<T>;

class Writer {
 public:
  std::vector<uint8_t> out;

  template <class T>
  Writer& operator()(const T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      out.push_back(v ? 1 : 0);
    } else if constexpr (std::is_enum_v<T>) {
      (*this)(static_cast<std::underlying_type_t<T>>(v));
    } else if constexpr (std::is_floating_point_v<T>) {
      using U = std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>;
      (*this)(std::bit_cast<U>(v));
    } else if constexpr (std::is_integral_v<T>) {
      using U = std::make_unsigned_t<T>;
      const U u = static_cast<U>(v);
      for (size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<uint8_t>(u >> (8 * i)));
    } else {
      fields(*this, v);
    }
    return *this;
  }
  void raw(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  }
  void string(const std::string& s) {
    (*this)(uint64_t(s.size()));
    raw(s.data(), s.size());
  }
  template <class T>
  void array(std::span<const T> v) {
    (*this)(uint64_t(v.size()));
    for (const T& x : v) (*this)(x);
  }
};

// Reads what Writer wrote. Any short read, a bool byte other than 0/1 or an enum value out of
// range turns `ok` off for good (later reads do nothing); callers check ok once per record.
class Reader {
 public:
  explicit Reader(std::span<const uint8_t> bytes) : in_(bytes) {}
  bool ok = true;
  size_t at() const { return at_; }
  size_t left() const { return in_.size() - at_; }

  template <class T>
  Reader& operator()(T& v) {
    if (!ok) return *this;
    if constexpr (std::is_same_v<T, bool>) {
      uint8_t b = 0;
      (*this)(b);
      if (b > 1) ok = false;
      v = b == 1;
    } else if constexpr (std::is_enum_v<T>) {
      std::underlying_type_t<T> u{};
      (*this)(u);
      v = static_cast<T>(u);
    } else if constexpr (std::is_floating_point_v<T>) {
      using U = std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>;
      U u = 0;
      (*this)(u);
      v = std::bit_cast<T>(u);
    } else if constexpr (std::is_integral_v<T>) {
      if (left() < sizeof(T)) {
        ok = false;
        return *this;
      }
      using U = std::make_unsigned_t<T>;
      U u = 0;
      for (size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>(u | (U(in_[at_ + i]) << (8 * i)));
      at_ += sizeof(T);
      v = static_cast<T>(u);
    } else {
      fields(*this, v);
    }
    return *this;
  }
  // Moves on n bytes (already checked by the caller, e.g. a verified section header).
  void skip(size_t n) {
    if (!ok || left() < n) ok = false;
    else at_ += n;
  }
  bool raw(void* p, size_t n) {
    if (!ok || left() < n) return ok = false;
    if (n > 0) std::memcpy(p, in_.data() + at_, n);
    at_ += n;
    return true;
  }
  bool string(std::string& s, uint64_t max_size = 4096) {
    uint64_t n = 0;
    (*this)(n);
    if (!ok || n > max_size || n > left()) return ok = false;
    s.resize(size_t(n));
    return raw(s.data(), size_t(n));
  }
  // The count is checked against the bytes left (every record has a fixed encoded size) before
  // anything is allocated.
  template <class T>
  bool array(std::vector<T>& v, uint64_t max_count = (1ull << 32));

 private:
  std::span<const uint8_t> in_;
  size_t at_ = 0;
};

// The encoded size of a record (every record type has a fixed one).
template <class T>
size_t encoded_size() {
  static const size_t n = [] {
    Writer w;
    w(T{});
    return w.out.size();
  }();
  return n;
}

template <class T>
bool Reader::array(std::vector<T>& v, uint64_t max_count) {
  uint64_t n = 0;
  (*this)(n);
  if (!ok || n > max_count || n > left() / encoded_size<T>()) return ok = false;
  v.resize(size_t(n));
  for (T& x : v) (*this)(x);
  return ok;
}

}  // namespace guff::world::snapshot
