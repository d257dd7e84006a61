// The animation state record (guff/wire/anim_state_codec.h; docs/wire-format.md "Animation state").
#include "guff/wire/anim_state_codec.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "guff/rig/clip.h"

namespace guff::net {
namespace {

using world::AnimCore;
using world::AnimState;

// ---- bytes ----------------------------------------------------------------------------------------

void put_u8(std::string& out, uint8_t v) { out.push_back(static_cast<char>(v)); }
void put_varint(std::string& out, uint32_t v) {
  while (v >= 0x80) {
    put_u8(out, static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  put_u8(out, static_cast<uint8_t>(v));
}
void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) put_u8(out, static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) put_u8(out, static_cast<uint8_t>(v >> (8 * i)));
}
void put_f32(std::string& out, float v) { put_u32(out, std::bit_cast<uint32_t>(v)); }
void put_f64(std::string& out, double v) { put_u64(out, std::bit_cast<uint64_t>(v)); }

struct Reader {
  std::string_view in;
  size_t at = 0;
  bool ok = true;

  bool has(size_t n) const { return ok && in.size() - at >= n; }
  uint8_t u8() {
    if (!has(1)) return ok = false, 0;
    return static_cast<uint8_t>(in[at++]);
  }
  // Minimal LEB128 of at most 5 bytes that fits 32 bits.
  uint32_t varint() {
    uint64_t v = 0;
    for (int i = 0; i < 5; ++i) {
      const uint8_t b = u8();
      if (!ok) return 0;
      v |= uint64_t(b & 0x7f) << (7 * i);
      if ((b & 0x80) == 0) {
        if ((i > 0 && b == 0) || v > UINT32_MAX) ok = false;
        return static_cast<uint32_t>(v);
      }
    }
    ok = false;
    return 0;
  }
  uint64_t u64() {
    if (!has(8)) return ok = false, 0;
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(static_cast<uint8_t>(in[at + size_t(i)])) << (8 * i);
    at += 8;
    return v;
  }
  uint32_t u32() {
    if (!has(4)) return ok = false, 0;
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(static_cast<uint8_t>(in[at + size_t(i)])) << (8 * i);
    at += 4;
    return v;
  }
  double f64() { return std::bit_cast<double>(u64()); }
  float f32() { return std::bit_cast<float>(u32()); }
};

// A joint as the wire has it: tx ty tz qx qy qz qw.
struct Floats7 {
  float v[7];
};
Floats7 floats_of(const Transform& t) {
  return {{t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w}};
}

bool same(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }
bool same(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same(Vec3 a, Vec3 b) { return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z); }

// ---- flags and cores --------------------------------------------------------------------------------

uint8_t flags_of(const AnimCore& c) {
  uint8_t f = 0;
  if (c.current.ended) f |= kFlagCurrentEnded;
  if (c.blending) f |= kFlagBlending;
  if (c.frozen) f |= kFlagFrozen;
  if (c.following.ended) f |= kFlagFollowingEnded;
  if (c.current_cycles) f |= kFlagCurrentCycles;
  if (c.following_cycles) f |= kFlagFollowingCycles;
  if (c.vertex_blend) f |= kFlagVertexBlend;
  return f;
}

// Sets the flags; a core that is not blending gets the default blend (and must have no blend flag).
bool apply_flags(AnimCore& c, uint8_t f) {
  if (f & 0x80) return false;
  const bool blending = (f & kFlagBlending) != 0;
  if (!blending && (f & ~(kFlagCurrentEnded | kFlagBlending)) != 0) return false;
  c.current.ended = (f & kFlagCurrentEnded) != 0;
  c.blending = blending;
  c.frozen = (f & kFlagFrozen) != 0;
  c.following.ended = (f & kFlagFollowingEnded) != 0;
  c.current_cycles = (f & kFlagCurrentCycles) != 0;
  c.following_cycles = (f & kFlagFollowingCycles) != 0;
  c.vertex_blend = (f & kFlagVertexBlend) != 0;
  if (!blending) {
    AnimCore idle;
    idle.current = c.current;
    c = idle;
  }
  return true;
}

// A freeze level, in full: flags, current sequence and frame, and while blending the rest.
void put_core(std::string& out, const AnimCore& c) {
  put_u8(out, flags_of(c));
  put_varint(out, static_cast<uint32_t>(c.current.sequence));
  put_f64(out, c.current.frame);
  if (!c.blending) return;
  put_varint(out, static_cast<uint32_t>(c.following.sequence));
  put_f64(out, c.following.frame);
  put_varint(out, static_cast<uint32_t>(c.blend_frames));
  put_f64(out, c.elapsed);
  for (float v : {c.offset.x, c.offset.y, c.offset.z}) put_f32(out, v);
}

bool read_core(Reader& r, AnimCore& c) {
  c = AnimCore{};
  if (!apply_flags(c, r.u8())) return false;
  c.current.sequence = static_cast<int32_t>(r.varint());
  c.current.frame = r.f64();
  if (c.blending) {
    c.following.sequence = static_cast<int32_t>(r.varint());
    c.following.frame = r.f64();
    c.blend_frames = static_cast<int32_t>(r.varint());
    c.elapsed = r.f64();
    c.offset.x = r.f32();
    c.offset.y = r.f32();
    c.offset.z = r.f32();
  }
  // Indices above INT32_MAX come out negative and fail valid_anim_state.
  return r.ok;
}

size_t joints_of(std::span<const playback::Sequence> seqs) {
  return seqs.empty() ? 0 : size_t(seqs[0].clip().num_joints());
}

void clear_freeze(AnimState& s) {
  s.freeze_depth = 0;
  for (AnimCore& level : s.freeze) level = AnimCore{};
  s.frozen_pose = {};
}

// The reference after the state's flags: what every other field is compared with.
AnimState with_flags(const AnimState& reference, uint8_t flags) {
  AnimState b = reference;
  apply_flags(b.core, flags);
  if (!b.core.frozen) clear_freeze(b);
  return b;
}

bool encodable(std::span<const playback::Sequence> seqs, const AnimState& s) {
  return world::valid_anim_state(seqs, s) && world::canonical_anim_state(s) &&
         (!s.core.frozen || s.freeze_depth > 0 || s.frozen_pose.size() == joints_of(seqs));
}

void encode_fields(const AnimState& s, const AnimState& reference, std::string& out) {
  const uint8_t flags = flags_of(s.core);
  const AnimState b = with_flags(reference, flags);
  const AnimCore &c = s.core, &bc = b.core;
  uint32_t mask = 0;
  if (flags != flags_of(reference.core)) mask |= kFieldFlags;
  if (c.current.sequence != bc.current.sequence) mask |= kFieldCurrentSequence;
  if (!same(c.current.frame, bc.current.frame)) mask |= kFieldCurrentFrame;
  if (c.blending) {
    if (c.following.sequence != bc.following.sequence) mask |= kFieldFollowingSequence;
    if (!same(c.following.frame, bc.following.frame)) mask |= kFieldFollowingFrame;
    if (c.blend_frames != bc.blend_frames) mask |= kFieldBlendFrames;
    if (!same(c.elapsed, bc.elapsed)) mask |= kFieldElapsed;
    if (!same(c.offset, bc.offset)) mask |= kFieldOffset;
  }
  if (!same(s.back, b.back)) mask |= kFieldBack;
  if (!same(s.step, b.step)) mask |= kFieldStep;
  if (c.frozen && !world::same_freeze(s, b)) mask |= kFieldFreeze;

  put_varint(out, mask);
  if (mask & kFieldFlags) put_u8(out, flags);
  if (mask & kFieldCurrentSequence) put_varint(out, static_cast<uint32_t>(c.current.sequence));
  if (mask & kFieldCurrentFrame) put_f64(out, c.current.frame);
  if (mask & kFieldFollowingSequence) put_varint(out, static_cast<uint32_t>(c.following.sequence));
  if (mask & kFieldFollowingFrame) put_f64(out, c.following.frame);
  if (mask & kFieldBlendFrames) put_varint(out, static_cast<uint32_t>(c.blend_frames));
  if (mask & kFieldElapsed) put_f64(out, c.elapsed);
  if (mask & kFieldOffset)
    for (float v : {c.offset.x, c.offset.y, c.offset.z}) put_f32(out, v);
  if (mask & kFieldBack) put_f64(out, s.back);
  if (mask & kFieldStep) put_f64(out, s.step);
  if (mask & kFieldFreeze) {
    put_u8(out, static_cast<uint8_t>(s.freeze_depth));
    if (s.freeze_depth > 0) {
      for (int i = 0; i < s.freeze_depth; ++i) put_core(out, s.freeze[i]);
    } else {
      put_varint(out, static_cast<uint32_t>(s.frozen_pose.size()));
      for (const Transform& t : s.frozen_pose)
        for (float v : floats_of(t).v) put_f32(out, v);
    }
  }
}

}  // namespace

bool encode_anim_state(std::span<const playback::Sequence> seqs, const AnimState& state, std::string& out) {
  if (!encodable(seqs, state)) return false;
  put_u8(out, kAnimStateAbsolute);
  encode_fields(state, AnimState{}, out);
  return true;
}

bool encode_anim_state_delta(std::span<const playback::Sequence> seqs, const AnimState& state,
                             const AnimState& baseline, uint32_t ticks, std::string& out) {
  if (ticks > kMaxDeltaTicks || !encodable(seqs, state) || !world::valid_anim_state(seqs, baseline)) return false;
  put_u8(out, kAnimStateDelta);
  put_varint(out, ticks);
  encode_fields(state, world::advance_anim_state(seqs, baseline, ticks), out);
  return true;
}

bool read_anim_state_header(std::string_view in, AnimStateHeader& out) {
  Reader r{in};
  const uint8_t kind = r.u8();
  if (!r.ok || (kind != kAnimStateAbsolute && kind != kAnimStateDelta)) return false;
  AnimStateHeader h;
  h.delta = kind == kAnimStateDelta;
  if (h.delta) {
    h.ticks = r.varint();
    if (!r.ok || h.ticks > kMaxDeltaTicks) return false;
  }
  out = h;
  return true;
}

const char* to_string(StateDecode s) {
  switch (s) {
    case StateDecode::kOk: return "ok";
    case StateDecode::kMalformed: return "malformed";
    case StateDecode::kNoBaseline: return "no baseline";
    case StateDecode::kInvalid: return "invalid";
    case StateDecode::kBadBuffer: return "bad buffer";
  }
  return "unknown";
}

StateDecode decode_anim_state(std::string_view in, std::span<const playback::Sequence> seqs, const AnimState* baseline,
                              AnimState& out, std::span<Transform> frozen_storage) {
  AnimStateHeader h;
  if (!read_anim_state_header(in, h)) return StateDecode::kMalformed;
  Reader r{in};
  r.u8();
  if (h.delta) r.varint();
  AnimState reference;
  if (h.delta) {
    if (baseline == nullptr) return StateDecode::kNoBaseline;
    if (!world::valid_anim_state(seqs, *baseline)) return StateDecode::kInvalid;
    reference = world::advance_anim_state(seqs, *baseline, h.ticks);
  }
  const uint32_t mask = r.varint();
  if (!r.ok || (mask >> kAnimStateFields) != 0) return StateDecode::kMalformed;
  const uint8_t flags = (mask & kFieldFlags) ? r.u8() : flags_of(reference.core);
  if (!r.ok) return StateDecode::kMalformed;
  if ((mask & kFieldFlags) && flags == flags_of(reference.core)) return StateDecode::kMalformed;
  AnimCore check;
  if (!apply_flags(check, flags)) return StateDecode::kMalformed;
  AnimState s = with_flags(reference, flags);
  AnimCore& c = s.core;
  if (!c.blending &&
      (mask & (kFieldFollowingSequence | kFieldFollowingFrame | kFieldBlendFrames | kFieldElapsed | kFieldOffset)) != 0)
    return StateDecode::kMalformed;
  if (!c.frozen && (mask & kFieldFreeze)) return StateDecode::kMalformed;
  // Each present field: read it, and it must change what the reference holds.
  bool changed = true;
  const auto seq = [&](int32_t& field) {
    const uint32_t v = r.varint();
    changed &= static_cast<uint32_t>(field) != v;
    field = static_cast<int32_t>(v);
  };
  const auto f64 = [&](double& field) {
    const double v = r.f64();
    changed &= !same(field, v);
    field = v;
  };
  if (mask & kFieldCurrentSequence) seq(c.current.sequence);
  if (mask & kFieldCurrentFrame) f64(c.current.frame);
  if (mask & kFieldFollowingSequence) seq(c.following.sequence);
  if (mask & kFieldFollowingFrame) f64(c.following.frame);
  if (mask & kFieldBlendFrames) seq(c.blend_frames);
  if (mask & kFieldElapsed) f64(c.elapsed);
  if (mask & kFieldOffset) {
    Vec3 v;
    v.x = r.f32();
    v.y = r.f32();
    v.z = r.f32();
    changed &= !same(v, c.offset);
    c.offset = v;
  }
  if (mask & kFieldBack) f64(s.back);
  if (mask & kFieldStep) f64(s.step);
  const size_t joints = joints_of(seqs);
  size_t pose_at = 0;      // where a sent frozen pose's floats start in `in` (0: none sent)
  bool keep_pose = false;  // the reference's frozen pose is kept
  if (mask & kFieldFreeze) {
    AnimState sent = s;
    clear_freeze(sent);
    const uint8_t depth = r.u8();
    if (!r.ok || depth > world::kMaxFreezeDepth) return StateDecode::kMalformed;
    sent.freeze_depth = depth;
    for (int i = 0; i < depth; ++i)
      if (!read_core(r, sent.freeze[i])) return StateDecode::kMalformed;
    if (depth == 0) {
      const uint32_t n = r.varint();
      if (!r.ok) return StateDecode::kMalformed;
      if (n != joints) return StateDecode::kInvalid;
      if (!r.has(size_t(n) * 28)) return StateDecode::kMalformed;
      if (frozen_storage.size() < joints) return StateDecode::kBadBuffer;
      pose_at = r.at;
      for (size_t k = 0; k < size_t(n) * 7; ++k)
        if (!std::isfinite(r.f32())) return StateDecode::kInvalid;
      sent.frozen_pose = frozen_storage.first(joints);
      // Compared with the reference's before the storage is written: they must differ.
      bool same_pose = s.freeze_depth == 0 && s.frozen_pose.size() == joints;
      for (size_t j = 0; same_pose && j < joints; ++j) {
        const Floats7 f = floats_of(s.frozen_pose[j]);
        same_pose = std::memcmp(f.v, in.data() + pose_at + 28 * j, 28) == 0;
      }
      changed &= !same_pose;
    } else {
      changed &= !world::same_freeze(sent, s);
    }
    s.freeze_depth = sent.freeze_depth;
    std::copy(sent.freeze, sent.freeze + world::kMaxFreezeDepth, s.freeze);
    s.frozen_pose = sent.frozen_pose;
  } else if (c.frozen && s.freeze_depth == 0 && !s.frozen_pose.empty()) {
    if (frozen_storage.size() < joints || s.frozen_pose.size() != joints) return StateDecode::kBadBuffer;
    keep_pose = true;
  }
  if (!r.ok || r.at != in.size() || !changed) return StateDecode::kMalformed;
  const std::span<const Transform> kept = s.frozen_pose;
  if (keep_pose) s.frozen_pose = frozen_storage.first(joints);
  if (!world::valid_anim_state(seqs, s) || !world::canonical_anim_state(s)) return StateDecode::kInvalid;
  // Accepted: only now the storage is written.
  if (pose_at != 0) {
    for (size_t j = 0; j < joints; ++j) {
      float v[7];
      std::memcpy(v, in.data() + pose_at + 28 * j, 28);
      frozen_storage[j] = Transform{Vec3(v[0], v[1], v[2]), Quat(v[6], v[3], v[4], v[5])};
    }
  } else if (keep_pose) {
    std::memmove(frozen_storage.data(), kept.data(), joints * sizeof(Transform));
  }
  out = s;
  return StateDecode::kOk;
}

}  // namespace guff::net
