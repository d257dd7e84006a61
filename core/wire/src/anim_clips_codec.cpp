// The clips payload (guff/wire/anim_clips_codec.h; docs/wire-format.md "Clips payload").
#include "guff/wire/anim_clips_codec.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "guff/rig/clip.h"

namespace guff::net {
namespace {

constexpr char kMagic[4] = {'G', 'C', 'L', 'P'};
constexpr uint8_t kVersion = 1;
constexpr const char* kWhat = "clips payload";
// Bounds a hostile payload cannot exceed whatever its counts say (each is also checked against
// the bytes left before anything is allocated).
constexpr uint32_t kMaxName = 4096;

void put_u8(std::string& out, uint8_t v) { out.push_back(static_cast<char>(v)); }
void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) put_u8(out, static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) put_u8(out, static_cast<uint8_t>(v >> (8 * i)));
}
void put_f32(std::string& out, float v) { put_u32(out, std::bit_cast<uint32_t>(v)); }
void put_varint(std::string& out, uint32_t v) {
  while (v >= 0x80) {
    put_u8(out, static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  put_u8(out, static_cast<uint8_t>(v));
}
void put_string(std::string& out, std::string_view s) {
  put_varint(out, static_cast<uint32_t>(s.size()));
  out.append(s);
}

struct Reader {
  explicit Reader(std::string_view bytes) : in(bytes) {}
  std::string_view in;
  size_t at = 0;
  std::string error;  // the first problem, with its byte offset

  bool ok() const { return error.empty(); }
  bool fail(const std::string& what) {
    if (ok()) error = "byte " + std::to_string(at) + ": " + what;
    return false;
  }
  // The Error of a problem at byte `where` (the first one recorded wins).
  Error error_at(size_t where, const std::string& what) {
    if (ok()) error = "byte " + std::to_string(where) + ": " + what;
    return Error{kWhat, 0, 0, error};
  }
  Error failed() const { return Error{kWhat, 0, 0, error}; }
  bool need(size_t n, const char* what) {
    if (!ok()) return false;
    if (in.size() - at < n) return fail(std::string("truncated: expected ") + what);
    return true;
  }
  uint8_t u8(const char* what) {
    if (!need(1, what)) return 0;
    return static_cast<uint8_t>(in[at++]);
  }
  uint32_t u32(const char* what) {
    if (!need(4, what)) return 0;
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(static_cast<uint8_t>(in[at + size_t(i)])) << (8 * i);
    at += 4;
    return v;
  }
  float f32(const char* what) { return std::bit_cast<float>(u32(what)); }
  double f64(const char* what) {
    const uint64_t lo = u32(what), hi = u32(what);
    return std::bit_cast<double>(lo | (hi << 32));
  }
  uint32_t varint(const char* what) {
    uint64_t v = 0;
    const size_t start = at;
    for (int i = 0; i < 5; ++i) {
      const uint8_t b = u8(what);
      if (!ok()) return 0;
      v |= uint64_t(b & 0x7f) << (7 * i);
      if ((b & 0x80) == 0) {
        if ((i > 0 && b == 0) || v > UINT32_MAX) {
          at = start;
          fail(std::string("a minimal varint of 32 bits: ") + what);
        }
        return static_cast<uint32_t>(v);
      }
    }
    at = start;
    fail(std::string("a varint of at most 5 bytes: ") + what);
    return 0;
  }
  std::string string(const char* what) {
    const uint32_t n = varint(what);
    if (n > kMaxName) return fail(std::string("a name of at most 4096 bytes: ") + what), std::string();
    if (!need(n, what)) return {};
    std::string s(in.substr(at, n));
    at += n;
    return s;
  }
};

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }
bool same_bits(Vec3 a, Vec3 b) { return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z); }
bool same_bits(const Aabb& a, const Aabb& b) { return same_bits(a.min, b.min) && same_bits(a.max, b.max); }

// A key's 7 floats: tx ty tz qx qy qz qw.
struct Key7 {
  float v[7];
};
Key7 floats_of(const Transform& t) {
  return {{t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w}};
}
Transform transform_of(const float* v) { return Transform{Vec3(v[0], v[1], v[2]), Quat(v[6], v[3], v[4], v[5])}; }

// What of a joint changes over the clip (the sent mask): bits 0..2 the translation components,
// bit 3 the rotation (its 4 floats together). Compared by bits, so a clip's payload holds exactly
// the numbers that vary, whatever its md5anim flagged.
constexpr uint8_t kSentRotation = 8;
uint8_t sent_mask(const Clip& clip, int j) {
  const Key7 first = floats_of(clip.keyframe(0)[size_t(j)]);
  uint8_t mask = 0;
  for (int f = 1; f < clip.num_frames(); ++f) {
    const Key7 k = floats_of(clip.keyframe(f)[size_t(j)]);
    for (int c = 0; c < 7; ++c)
      if (std::bit_cast<uint32_t>(k.v[c]) != std::bit_cast<uint32_t>(first.v[c]))
        mask |= c < 3 ? uint8_t(1u << c) : kSentRotation;
  }
  return mask;
}
bool sent(uint8_t mask, int c) { return c < 3 ? ((mask >> c) & 1) != 0 : (mask & kSentRotation) != 0; }

void put_clip(std::string& out, const Clip& clip) {
  const int nj = clip.num_joints(), nf = clip.num_frames();
  put_string(out, clip.name());
  put_u32(out, static_cast<uint32_t>(clip.frame_rate()));
  put_u32(out, static_cast<uint32_t>(nf));
  for (const uint8_t f : clip.joint_flags()) put_u8(out, f);
  std::vector<uint8_t> masks(static_cast<size_t>(nj));
  for (int j = 0; j < nj; ++j) put_u8(out, masks[size_t(j)] = sent_mask(clip, j));
  // Base values: keyframe 0's, +0 where the value is sent per frame.
  for (int j = 0; j < nj; ++j) {
    const Key7 k = floats_of(clip.keyframe(0)[size_t(j)]);
    for (int c = 0; c < 7; ++c) put_f32(out, sent(masks[size_t(j)], c) ? 0.0f : k.v[c]);
  }
  for (int f = 0; f < nf; ++f) {
    const auto key = clip.keyframe(f);
    for (int j = 0; j < nj; ++j) {
      const Key7 k = floats_of(key[size_t(j)]);
      for (int c = 0; c < 7; ++c)
        if (sent(masks[size_t(j)], c)) put_f32(out, k.v[c]);
    }
  }
  for (int f = 0; f < nf; ++f) {
    const Aabb& b = clip.frame_bounds(f);
    for (float v : {b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z}) put_f32(out, v);
  }
}

Result<std::shared_ptr<const Clip>> read_clip(Reader& r, const Skeleton& skeleton) {
  const size_t nj = size_t(skeleton.num_joints());
  const size_t clip_at = r.at;
  const std::string name = r.string("clip name");
  const uint32_t frame_rate = r.u32("frame rate");
  const uint32_t nf = r.u32("frame count");
  if (r.ok() && (frame_rate == 0 || frame_rate > (1u << 24) || nf == 0 || nf > (1u << 24)))
    return r.error_at(r.at - 8, "a frame rate of 1 .. 2^24 and 1 .. 2^24 frames");
  if (!r.need(nj * 30, "joint flags, sent masks and base values")) return r.failed();
  std::vector<uint8_t> flags(nj), masks(nj);
  for (uint8_t& f : flags)
    if ((f = r.u8("joint flags")) > 63) return r.error_at(r.at - 1, "joint flags 0..63");
  size_t per_frame = 0;
  const size_t masks_at = r.at;
  for (uint8_t& m : masks) {
    if ((m = r.u8("sent mask")) > 15) return r.error_at(r.at - 1, "a sent mask 0..15");
    for (int c = 0; c < 7; ++c) per_frame += sent(m, c);
  }
  std::vector<float> base(nj * 7);
  for (size_t j = 0; j < nj; ++j)
    for (int c = 0; c < 7; ++c) {
      const float v = base[7 * j + size_t(c)] = r.f32("base value");
      if (!std::isfinite(v)) return r.error_at(r.at - 4, "a finite base value");
      if (sent(masks[j], c) && std::bit_cast<uint32_t>(v) != 0)
        return r.error_at(r.at - 4, "+0 for a value sent per frame");
    }
  if (!r.need(4 * size_t(nf) * per_frame + 24 * size_t(nf), "the frames' values and bounds")) return r.failed();
  std::vector<Transform> keys(size_t(nf) * nj);
  std::vector<uint8_t> varies(nj, 0);
  for (size_t f = 0; f < nf; ++f)
    for (size_t j = 0; j < nj; ++j) {
      float v[7];
      for (int c = 0; c < 7; ++c) {
        v[c] = sent(masks[j], c) ? r.f32("value") : base[7 * j + size_t(c)];
        if (!std::isfinite(v[c])) return r.error_at(r.at - 4, "a finite value");
      }
      keys[f * nj + j] = transform_of(v);
      // A value sent per frame must change somewhere (else it belongs in the base): canonical bytes.
      if (f > 0) {
        const Key7 a = floats_of(keys[j]), b = floats_of(keys[f * nj + j]);
        for (int c = 0; c < 7; ++c)
          if (std::bit_cast<uint32_t>(a.v[c]) != std::bit_cast<uint32_t>(b.v[c]))
            varies[j] |= c < 3 ? uint8_t(1u << c) : kSentRotation;
      }
    }
  for (size_t j = 0; j < nj; ++j)
    if (varies[j] != masks[j])
      return r.error_at(masks_at + j, "clip \"" + name + "\": joint " + std::to_string(j) +
                                          "'s sent mask names values that do not change (canonical payloads send only "
                                          "what changes)");
  std::vector<Aabb> bounds(nf);
  for (Aabb& b : bounds) {
    float v[6];
    for (float& x : v)
      if (std::isnan(x = r.f32("bounds")))
        return r.error_at(r.at - 4, "bounds that are numbers");  // an empty box is infinite
    b = Aabb{Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5])};
  }
  if (!r.ok()) return r.failed();
  auto clip = Clip::from_keys(name, skeleton, static_cast<int>(frame_rate), keys, flags, bounds);
  if (!clip) return r.error_at(clip_at, "clip \"" + name + "\": " + clip.error().message);
  return clip;
}

// The decoded type against the original: every bit the sampling reads.
std::string first_difference(const world::CharacterType& a, const world::CharacterType& b) {
  if (a.sequences().size() != b.sequences().size()) return "sequence count";
  if (std::bit_cast<uint64_t>(a.fps_ref()) != std::bit_cast<uint64_t>(b.fps_ref())) return "fps_ref";
  for (size_t i = 0; i < a.sequences().size(); ++i) {
    const playback::Sequence &s = a.sequences()[i], &t = b.sequences()[i];
    const Clip &x = s.clip(), &y = t.clip();
    const std::string where = "sequence \"" + s.name() + "\" (clip \"" + x.name() + "\"): ";
    if (s.name() != t.name() || s.cycles() != t.cycles() || s.root_motion() != t.root_motion() ||
        s.length() != t.length() ||
        !std::equal(s.counts().begin(), s.counts().end(), t.counts().begin(), t.counts().end()))
      return where + "plan";
    if (x.name() != y.name() || x.num_frames() != y.num_frames() || x.frame_rate() != y.frame_rate() ||
        x.num_joints() != y.num_joints() || !same_bits(x.total_delta(), y.total_delta()) ||
        !std::equal(x.joint_flags().begin(), x.joint_flags().end(), y.joint_flags().begin(), y.joint_flags().end()) ||
        !std::equal(x.roots().begin(), x.roots().end(), y.roots().begin(), y.roots().end()))
      return where + "header";
    for (int f = 0; f < x.num_frames(); ++f) {
      if (!same_bits(x.frame_bounds(f), y.frame_bounds(f))) return where + "bounds of frame " + std::to_string(f);
      const auto p = x.keyframe(f), q = y.keyframe(f);
      for (size_t j = 0; j < p.size(); ++j)
        if (std::memcmp(&p[j], &q[j], sizeof(Transform)) != 0) {
          const Transform &u = p[j], &v = q[j];
          char values[256];
          std::snprintf(values, sizeof values,
                        " (%.9g %.9g %.9g %.9g %.9g %.9g %.9g, decoded %.9g %.9g %.9g %.9g %.9g %.9g %.9g)",
                        double(u.translation.x), double(u.translation.y), double(u.translation.z), double(u.rotation.x),
                        double(u.rotation.y), double(u.rotation.z), double(u.rotation.w), double(v.translation.x),
                        double(v.translation.y), double(v.translation.z), double(v.rotation.x), double(v.rotation.y),
                        double(v.rotation.z), double(v.rotation.w));
          return where + "keyframe " + std::to_string(f) + " joint " + std::to_string(j) + values;
        }
    }
  }
  return {};
}

}  // namespace

uint64_t type_clips_hash(std::string_view payload) {
  uint64_t h = 0xcbf29ce484222325ull;
  const size_t n = payload.size() >= 8 ? payload.size() - 8 : 0;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<uint8_t>(payload[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

uint64_t stored_type_clips_hash(std::string_view payload) {
  if (payload.size() < 8) return 0;
  uint64_t h = 0;
  for (size_t i = 0; i < 8; ++i) h |= uint64_t(static_cast<uint8_t>(payload[payload.size() - 8 + i])) << (8 * i);
  return h;
}

Result<std::string> encode_type_clips(const world::CharacterType& type) {
  std::string out(kMagic, 4);
  put_u8(out, kVersion);
  put_u32(out, static_cast<uint32_t>(type.num_joints()));
  put_u64(out, std::bit_cast<uint64_t>(type.fps_ref()));
  put_string(out, type.name());
  // Each clip once, in the order the sequences first use it.
  std::vector<const Clip*> clips;
  std::vector<uint32_t> clip_of;
  for (const playback::Sequence& s : type.sequences()) {
    size_t k = 0;
    while (k < clips.size() && clips[k] != &s.clip()) ++k;
    if (k == clips.size()) clips.push_back(&s.clip());
    clip_of.push_back(static_cast<uint32_t>(k));
  }
  put_u32(out, static_cast<uint32_t>(clips.size()));
  for (const Clip* c : clips) put_clip(out, *c);
  put_u32(out, static_cast<uint32_t>(type.sequences().size()));
  for (size_t i = 0; i < type.sequences().size(); ++i) {
    const playback::Sequence& s = type.sequences()[i];
    put_string(out, s.name());
    put_u32(out, clip_of[i]);
    put_u8(out, static_cast<uint8_t>((s.cycles() ? 1 : 0) | (s.root_motion() ? 2 : 0)));
    for (int n : s.counts()) put_varint(out, static_cast<uint32_t>(n));
  }
  put_u64(out, 0);
  const uint64_t h = type_clips_hash(out);
  out.resize(out.size() - 8);
  put_u64(out, h);
  // The payload must give back exactly these clips (whatever a clip's storage does with its keys,
  // what the client samples must be what the server samples).
  auto decoded = decode_type_clips(out, type.model().skeleton);
  if (!decoded) return Error{type.name(), 0, 0, "clips payload does not decode: " + decoded.error().message};
  if (const std::string d = first_difference(type, **decoded); !d.empty())
    return Error{type.name(), 0, 0, "clips payload does not reproduce the " + d};
  return out;
}

Result<std::shared_ptr<const world::CharacterType>> decode_type_clips(std::string_view payload,
                                                                      std::shared_ptr<const Skeleton> skeleton) {
  if (!skeleton) return Error{kWhat, 0, 0, "no skeleton"};
  Reader r{payload};
  if (payload.size() < 5 || std::memcmp(payload.data(), kMagic, 4) != 0)
    return Error{kWhat, 0, 0, "byte 0: expected the magic \"GCLP\""};
  r.at = 4;
  if (r.u8("version") != kVersion) return Error{kWhat, 0, 0, "byte 4: expected version 1"};
  if (payload.size() < 8 + 5 || stored_type_clips_hash(payload) != type_clips_hash(payload))
    return Error{kWhat, 0, 0,
                 "byte " + std::to_string(payload.size() < 8 ? 0 : payload.size() - 8) +
                     ": the content hash does not match the bytes"};
  r.in = payload.substr(0, payload.size() - 8);  // the hash is checked; the rest must end exactly before it
  const uint32_t joints = r.u32("joint count");
  if (r.ok() && joints != uint32_t(skeleton->num_joints()))
    return Error{kWhat, 0, 0,
                 "byte 5: the clips have " + std::to_string(joints) + " joints but the skeleton has " +
                     std::to_string(skeleton->num_joints())};
  world::CharacterTypeSpec spec;
  spec.fsm.settings.fps_ref = r.f64("fps_ref");
  if (r.ok() && !(spec.fsm.settings.fps_ref > 0.0 && std::isfinite(spec.fsm.settings.fps_ref)))
    return Error{kWhat, 0, 0, "byte 9: expected a finite fps_ref > 0"};
  spec.name = r.string("type name");
  std::vector<std::shared_ptr<const Clip>> clips;
  const uint32_t nclips = r.u32("clip count");
  if (r.ok() && size_t(nclips) * (9 + 30 * size_t(joints)) > r.in.size() - r.at)
    return r.error_at(r.at - 4, "a clip count that fits the payload");
  for (uint32_t k = 0; k < nclips && r.ok(); ++k) {
    auto clip = read_clip(r, *skeleton);
    if (!clip) return clip.error();
    clips.push_back(*clip);
  }
  const uint32_t nseqs = r.u32("sequence count");
  if (r.ok() && size_t(nseqs) * 6 > r.in.size() - r.at)
    return r.error_at(r.at - 4, "a sequence count that fits the payload");
  for (uint32_t k = 0; k < nseqs && r.ok(); ++k) {
    world::SequenceSpec s;
    s.name = r.string("sequence name");
    const uint32_t c = r.u32("clip index");
    if (r.ok() && c >= clips.size()) return r.error_at(r.at - 4, "a clip index in range");
    const uint8_t flags = r.u8("sequence flags");
    if (r.ok() && flags > 3) return r.error_at(r.at - 1, "sequence flags 0..3");
    if (!r.ok()) break;
    s.clip = clips[c];
    s.cycles = (flags & 1) != 0;
    s.root_motion = (flags & 2) != 0;
    s.counts.resize(size_t(s.clip->num_frames() - 1));
    for (int& n : s.counts) {
      const uint32_t v = r.varint("intermediate frames");
      if (r.ok() && v > (1u << 24)) return r.error_at(r.at - 1, "at most 2^24 intermediate frames");
      n = static_cast<int>(v);
    }
    spec.sequences.push_back(std::move(s));
  }
  if (r.ok() && r.at != r.in.size()) r.fail("the content hash after the last sequence");
  if (!r.ok()) return r.failed();
  spec.model.skeleton = std::move(skeleton);
  auto type = world::CharacterType::build(std::move(spec));
  if (!type) return Error{kWhat, 0, 0, type.error().message};
  return type;
}

}  // namespace guff::net
