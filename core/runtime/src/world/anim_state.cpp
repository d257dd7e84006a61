// The replicated animation state (guff/world/anim_state.h): extraction from the World, sampling,
// prediction, checks.
#include "guff/world/anim_state.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "guff/rig/clip.h"
#include "guff/world/character_type.h"
#include "guff/world/world.h"
#include "world/world_internal.h"

namespace guff::world {
namespace {

bool same_bits(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }
bool same_bits(Vec3 a, Vec3 b) {
  return std::bit_cast<uint32_t>(a.x) == std::bit_cast<uint32_t>(b.x) &&
         std::bit_cast<uint32_t>(a.y) == std::bit_cast<uint32_t>(b.y) &&
         std::bit_cast<uint32_t>(a.z) == std::bit_cast<uint32_t>(b.z);
}
bool same_player(const AnimPlayerState& a, const AnimPlayerState& b) {
  return a.sequence == b.sequence && same_bits(a.frame, b.frame) && a.ended == b.ended;
}
bool finite(Vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

size_t joints_of(std::span<const playback::Sequence> seqs) {
  return seqs.empty() ? 0 : size_t(seqs[0].clip().num_joints());
}

bool player_ok(std::span<const playback::Sequence> seqs, const AnimPlayerState& p) {
  return p.sequence >= 0 && size_t(p.sequence) < seqs.size() && std::isfinite(p.frame);
}

bool core_ok(std::span<const playback::Sequence> seqs, const AnimCore& c) {
  if (!player_ok(seqs, c.current)) return false;
  if (!c.blending) return !c.frozen;
  return player_ok(seqs, c.following) && c.blend_frames >= 0 && std::isfinite(c.elapsed) && finite(c.offset);
}

bool core_canonical(const AnimCore& c) {
  if (c.blending) return true;
  AnimCore idle;
  idle.current = c.current;
  return same_core(c, idle);
}

}  // namespace

AnimCore anim_core(const playback::Animator& a) {
  AnimCore c;
  c.current = {a.current.sequence, a.current.frame, a.current.ended};
  c.following = {a.following.sequence, a.following.frame, a.following.ended};
  c.blending = a.blend.active;
  c.frozen = a.blend.frozen;
  c.current_cycles = a.blend.params.current_cycles;
  c.following_cycles = a.blend.params.following_cycles;
  c.vertex_blend = a.blend.params.vertices;
  c.blend_frames = a.blend.params.blend_frames;
  c.elapsed = a.blend.elapsed;
  c.offset = a.blend.offset;
  return c;
}

playback::Animator to_animator(const AnimCore& c) {
  playback::Animator a;
  a.current.sequence = c.current.sequence;
  a.current.frame = c.current.frame;
  a.current.ended = c.current.ended;
  a.following.sequence = c.following.sequence;
  a.following.frame = c.following.frame;
  a.following.ended = c.following.ended;
  a.blend.active = c.blending;
  a.blend.frozen = c.frozen;
  a.blend.params.blend_frames = c.blend_frames;
  a.blend.params.current_cycles = c.current_cycles;
  a.blend.params.following_cycles = c.following_cycles;
  a.blend.params.vertices = c.vertex_blend;
  a.blend.elapsed = c.elapsed;
  a.blend.offset = c.offset;
  return a;
}

bool same_core(const AnimCore& a, const AnimCore& b) {
  return same_player(a.current, b.current) && same_player(a.following, b.following) && a.blending == b.blending &&
         a.frozen == b.frozen && a.current_cycles == b.current_cycles && a.following_cycles == b.following_cycles &&
         a.vertex_blend == b.vertex_blend && a.blend_frames == b.blend_frames && same_bits(a.elapsed, b.elapsed) &&
         same_bits(a.offset, b.offset);
}

bool same_freeze(const AnimState& a, const AnimState& b) {
  if (a.freeze_depth != b.freeze_depth || a.frozen_pose.size() != b.frozen_pose.size()) return false;
  for (int i = 0; i < a.freeze_depth && i < kMaxFreezeDepth; ++i)
    if (!same_core(a.freeze[i], b.freeze[i])) return false;
  return a.frozen_pose.empty() ||
         std::memcmp(a.frozen_pose.data(), b.frozen_pose.data(), a.frozen_pose.size() * sizeof(Transform)) == 0;
}

bool same_anim_state(const AnimState& a, const AnimState& b) {
  return same_core(a.core, b.core) && same_bits(a.back, b.back) && same_bits(a.step, b.step) && same_freeze(a, b);
}

bool valid_anim_state(std::span<const playback::Sequence> seqs, const AnimState& s) {
  if (seqs.empty() || !core_ok(seqs, s.core)) return false;
  if (!std::isfinite(s.back) || s.back < 0.0 || !std::isfinite(s.step) || s.step < 0.0) return false;
  if (!s.core.frozen) return true;
  if (s.freeze_depth < 0 || s.freeze_depth > kMaxFreezeDepth) return false;
  if (s.freeze_depth == 0) return s.frozen_pose.size() >= joints_of(seqs);
  for (int i = 0; i < s.freeze_depth; ++i)
    if (!core_ok(seqs, s.freeze[i]) || s.freeze[i].frozen != (i + 1 < s.freeze_depth)) return false;
  return true;
}

bool canonical_anim_state(const AnimState& s) {
  if (!core_canonical(s.core)) return false;
  if (!s.core.frozen) return s.freeze_depth == 0 && s.frozen_pose.empty();
  if (s.freeze_depth > 0 && !s.frozen_pose.empty()) return false;
  for (int i = 0; i < s.freeze_depth && i < kMaxFreezeDepth; ++i)
    if (!core_canonical(s.freeze[i])) return false;
  return true;
}

size_t anim_scratch_size(const AnimState& s, size_t joints) {
  return s.core.frozen && s.freeze_depth > 0 ? 3 * joints : joints;
}

bool sample_local_pose(std::span<const playback::Sequence> seqs, const AnimState& s, std::span<Transform> out,
                       std::span<Transform> scratch) {
  if (!valid_anim_state(seqs, s)) return false;
  const size_t n = joints_of(seqs);
  if (out.size() < n || scratch.size() < anim_scratch_size(s, n)) return false;
  const std::span<Transform> following = scratch.first(n);
  std::span<const Transform> frozen = s.frozen_pose;
  if (s.core.frozen && s.freeze_depth > 0) {
    // The frozen side is the pose the World sampled from freeze[0] at the tick before the
    // interruption, which itself may have been frozen from freeze[1]...: rebuild it deepest first,
    // alternating between two poses of scratch (each level reads the one below).
    const std::span<Transform> levels[2] = {scratch.subspan(n, n), scratch.subspan(2 * n, n)};
    std::span<const Transform> below;
    for (int i = s.freeze_depth - 1; i >= 0; --i) {
      const std::span<Transform> into = levels[i & 1];
      if (!to_animator(s.freeze[i]).evaluate(seqs, below, following, into)) return false;
      below = into;
    }
    frozen = below;
  }
  return to_animator(s.core).evaluate(seqs, frozen, following, out, s.back);
}

bool sample_local_pose(const CharacterType& type, const AnimState& s, std::span<Transform> out, AnimScratch& scratch) {
  const size_t need = anim_scratch_size(s, size_t(type.num_joints()));
  if (scratch.pose.size() < need) scratch.pose.resize(need);
  return sample_local_pose(type.sequences(), s, out, scratch.pose);
}

AnimState advance_anim_state(std::span<const playback::Sequence> seqs, const AnimState& s, uint32_t ticks) {
  AnimState r = s;
  playback::Animator a = to_animator(s.core);
  for (uint32_t k = 0; k < ticks; ++k) a.advance(seqs, s.step);
  r.core = anim_core(a);
  if (!r.core.frozen) {
    r.freeze_depth = 0;
    for (AnimCore& level : r.freeze) level = AnimCore{};
    r.frozen_pose = {};
  }
  return r;
}

// ---- the World's side ---------------------------------------------------------------------------

namespace detail {

void record_freeze(FreezeRecord& r, const AnimCore& before) {
  if (!before.frozen) {
    r.depth = 1;
    r.levels[0] = before;
    return;
  }
  // `before` was itself frozen from the chain r holds: it goes in front, when that chain is known
  // and the result fits; otherwise the chain is unknown from now on (the state carries the pose).
  if (r.depth <= 0 || r.depth >= kMaxFreezeDepth) {
    r.depth = 0;
    return;
  }
  for (int i = r.depth; i > 0; --i) r.levels[i] = r.levels[i - 1];
  r.levels[0] = before;
  ++r.depth;
}

}  // namespace detail

bool World::anim_state(CharacterId id, double fps, AnimState& out) const {
  const SlotTable::Slot* l = impl_->find(id);
  if (l == nullptr) return false;
  const detail::Pool& pool = impl_->pools[size_t(l->pool)];
  const size_t i = size_t(l->index);
  const detail::CharacterState& c = pool.chars[i];
  const CharacterType& type = *pool.type;
  out = AnimState{};
  out.core = anim_core(c.anim);
  // sample_observed's rule: an observer whose grid point is (within 1e-6 of) the clock sees the tick's pose.
  const double back = fps > 0.0 ? detail::observe(c.clock, fps, type.fps_ref()).back : 0.0;
  out.back = back < 1e-6 ? 0.0 : back;
  out.step = impl_->in.dt * type.fps_ref();  // the frames update_character advances per tick
  if (out.core.frozen) {
    const detail::FreezeRecord* r = i < pool.freeze.size() ? &pool.freeze[i] : nullptr;
    if (r != nullptr && r->depth > 0) {
      out.freeze_depth = r->depth;
      std::copy(r->levels, r->levels + r->depth, out.freeze);
    } else {
      out.frozen_pose = pool.block(i, 2);
    }
  }
  return true;
}

}  // namespace guff::world
