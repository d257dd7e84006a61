#pragma once
// AnimState: exactly what determines a character's parent-relative (local) pose at one tick, as a
// plain value: the replicated animation state. A receiver that holds the character type's
// sequences (clips and segment plans; guff/wire/anim_clips_codec.h serializes them) turns a state
// into the pose with sample_local_pose(), bit for bit the pose the World computed: the World's own
// tick (finish_pose) and its observers (World::sample_observed) sample through the same function.
// docs/wire-format.md "Animation state" gives the encoding (guff/wire/anim_state_codec.h).
//
// What the pose depends on (playback/transition.h, Animator::evaluate), hence what is here:
// * the current player: sequence, playback frame, held at its end (`ended`: an observer's earlier
//   clock does not wrap on a held sequence);
// * while a blend runs: the following player, the blend's length B, the frames elapsed (the weight
//   t = elapsed / B), the cycle flags of both sides (how an observer's earlier clock wraps), the
//   positioning offset added to the following's roots, and whether the skinned vertices cross-fade
//   (not a joint-pose input; a receiver that skins needs it);
// * an interrupted blend's frozen side: the blended pose at the interruption. The World froze the
//   pose of the tick before (its `local`), so that pose is described by the state that produced it:
//   freeze[0], whose own frozen side (if any) is freeze[1], and so on (a chain of interruptions, at
//   most kMaxFreezeDepth). When the World does not know the chain (restored from a snapshot
//   mid-blend, or a longer chain) the state carries the pose itself (frozen_pose);
// * `back`: how far before the tick's clocks an observer samples (playback::ObserverClock; 0 for the
//   tick's own pose): an observer at another rate than fps_ref sees the clock on its own grid.
// The per-segment intermediate frames (the designer's timing T applied) are the type's
// (Sequence::counts, in the clips payload); the adaptive factor acts only through `back`.
// Not here: the FSM, life, the world transform (root motion moves it), bounds.
// `step` is not a pose input: the playback frames the clocks advance per world tick (dt * fps_ref of
// the last tick), which lets a receiver predict a later tick's state (advance_anim_state).
//
// Plain data, no allocation. frozen_pose is a view (the World's frozen-pose block, valid until the
// World's next non-const call; or a decoder's buffer). States are canonical: a player or blend
// that is not in use holds the default values (the World's Animator keeps them so), which makes
// same_anim_state() and the codec's "unchanged" rule exact.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "guff/base/math.h"
#include "guff/playback/sequence.h"
#include "guff/playback/transition.h"

namespace guff::world {

class CharacterType;

// One side's clock (playback::Player without its wrap count, which the pose does not use).
struct AnimPlayerState {
  int32_t sequence = -1;  // index into the type's sequences; -1: none (following, no blend)
  double frame = 0.0;     // playback frame in [0, L]
  bool ended = false;     // held at L (played once)
};

// The Animator's pose inputs: both players and the blend.
struct AnimCore {
  AnimPlayerState current;
  AnimPlayerState following;  // default unless blending
  bool blending = false;
  bool frozen = false;            // the current side is a frozen pose (blending only)
  bool current_cycles = false;    // BlendParams: the current may wrap during the blend
  bool following_cycles = false;  // BlendParams: the following may wrap during the blend
  bool vertex_blend = false;      // BlendParams::vertices
  int32_t blend_frames = 0;       // B >= 0
  double elapsed = 0.0;           // playback frames since the blend started
  Vec3 offset{0.0f};              // positioning offset (model space) on the following's roots
};

inline constexpr int kMaxFreezeDepth = 4;

struct AnimState {
  AnimCore core;
  double back = 0.0;  // playback frames before the tick's clocks that the pose is sampled at (>= 0)
  double step = 0.0;  // playback frames per world tick (prediction only; not a pose input)
  // The frozen side while core.frozen: freeze[0 .. freeze_depth) when freeze_depth > 0 (freeze[i]
  // frozen exactly when i + 1 < freeze_depth), else frozen_pose (>= the type's joints). Both empty
  // when not frozen.
  int32_t freeze_depth = 0;
  AnimCore freeze[kMaxFreezeDepth];
  std::span<const Transform> frozen_pose;
};

// The core of an Animator, and an Animator that evaluates and advances like it (wrap counts 0, no
// transition index, positioning on; frozen bounds and centre empty: they are not pose inputs).
AnimCore anim_core(const playback::Animator& a);
playback::Animator to_animator(const AnimCore& c);

// Exact (bitwise) equality: doubles and floats by their bits, frozen poses by their contents.
bool same_core(const AnimCore& a, const AnimCore& b);
bool same_freeze(const AnimState& a, const AnimState& b);  // the frozen sides (both empty counts)
bool same_anim_state(const AnimState& a, const AnimState& b);

// True when sample_local_pose can evaluate the state for these sequences: indices in range, every
// number finite, back and step >= 0, B >= 0, the freeze chain well formed, a raw frozen pose of at
// least the joint count. (A state from the World always is; a decoded one is checked.)
bool valid_anim_state(std::span<const playback::Sequence> seqs, const AnimState& s);
// True when the unused parts hold the default values (what the World and the codec produce).
bool canonical_anim_state(const AnimState& s);

// Transforms of scratch sample_local_pose needs for a state: `joints` (the following side), and
// two more poses to rebuild a frozen side from its chain.
size_t anim_scratch_size(const AnimState& s, size_t joints);

// The local pose of the state into out (>= joints). Evaluates playback::Animator::evaluate on the
// state (each level of a freeze chain first, deepest first, into scratch). No allocation. False,
// with out unspecified, when the state is not valid for seqs or a span is too small.
bool sample_local_pose(std::span<const playback::Sequence> seqs, const AnimState& s, std::span<Transform> out,
                       std::span<Transform> scratch);

// Caller-owned scratch for the CharacterType overload; grows on first use, then reused.
struct AnimScratch {
  std::vector<Transform> pose;
};
bool sample_local_pose(const CharacterType& type, const AnimState& s, std::span<Transform> out, AnimScratch& scratch);

// The state `ticks` world ticks later when nothing but the clocks moves (no transition starts):
// Animator::advance by s.step, `ticks` times, as the World's tick does. back, step and the frozen
// side are kept (dropped when the blend ends). The prediction a delta encoding is relative to.
// `s` must be valid for seqs.
AnimState advance_anim_state(std::span<const playback::Sequence> seqs, const AnimState& s, uint32_t ticks);

}  // namespace guff::world
