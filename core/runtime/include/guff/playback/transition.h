#pragma once
// Transitions between sequences (paper section 4) and the per-character animation state that
// plays them: a current player, a following player while a blend runs, and the blend.
//
// A blend of B playback frames starts at some frame of the current sequence (deterministic: a
// configured frame; non-deterministic: whenever the event came) and aligns current frame p0 + j
// with following frame j, j = 0..B (the alignment tuning/transitions.h analyses). Each tick:
//  * positioning (eq. 2): when the blend starts, the following sequence is remapped so that its
//    model centre starts where the current pose's centre is: offset = c_a - c_f, horizontal (X, Y;
//    Z is up and both poses stand on the same floor), added to the following pose's roots. When
//    the blend ends the offset moves into the character's world position, so nothing jumps;
//  * cross-fade (eq. 3): A = (1 - t) A_a + t A_f with t = j / B, on joint transforms (lerp +
//    slerp, BlendJob); crossfade_vertices() is the paper's per-vertex form, for comparison;
//  * the cycle flags of the transition hold during the blend: a current sequence that may cycle
//    wraps to frame 0 when it reaches L (so a root that moves in the pose snaps back and returns
//    as t grows: "displace and back"); one that may not cycle ends the blend there, the following
//    taking full weight at once ("jump", the paper's "goes smoothly then suddenly jumps"); a
//    following sequence that may not cycle holds its last frame for the rest of the blend;
//  * root motion (Doom 3): sequences with root_motion keep the root (joint 0) in place in the pose;
//    its delta per tick, wraps included, moves the character instead, blended with the weights.
//    In a skeleton with several roots the others are plain joints: no root motion is taken out.
//
// A transition requested while a blend runs: BlendPolicy::kInterrupt (default) freezes the current
// blended pose and blends from it into the new sequence; kWait refuses (the paper: the following
// sequence cannot be the current of another transition until its blend is over), so the caller
// retries later and a deterministic transition waits for its frame in the next cycle.
//
// Everything here is plain data plus functions over caller-owned spans: no allocation.

#include <cstdint>
#include <span>

#include "guff/base/math.h"
#include "guff/playback/player.h"
#include "guff/playback/sequence.h"

namespace guff {
class Mesh;
class Skeleton;
struct JointMatrix;
}  // namespace guff

namespace guff::playback {

enum class BlendPolicy : uint8_t { kInterrupt = 0, kWait = 1 };

// How a transition blends (from the configuration's Transition).
struct BlendParams {
  int32_t blend_frames = 0;       // B >= 0; 0 cuts at once
  bool current_cycles = false;    // the current sequence may wrap during the blend
  bool following_cycles = false;  // the following sequence may wrap during the blend
  bool positioning = true;        // eq. 2 (off only to show what it fixes)
  bool vertices = false;          // cross-fade skinned vertices (the paper's per-vertex form)
};

// A blend in progress. Plain value.
struct Blend {
  bool active = false;
  bool frozen = false;  // the current side is a frozen pose (an interrupted blend)
  BlendParams params;
  double elapsed = 0.0;     // playback frames since the blend started, [0, B]
  Vec3 offset{0.0f};        // positioning offset added to the following's roots (model space)
  int32_t transition = -1;  // the FSM transition that started it (-1: none / forced)

  float weight() const {
    if (!active) return 0.0f;
    if (params.blend_frames <= 0) return 1.0f;
    const double t = elapsed / static_cast<double>(params.blend_frames);
    return static_cast<float>(t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t);
  }
};

// What one Animator::advance did.
struct AnimatorStep {
  Vec3 root_delta{0.0f};     // model-space root motion to apply to the character (blended)
  Vec3 folded_offset{0.0f};  // positioning offset to move into the world position (blend ended)
  bool blend_finished = false;
  bool blend_cut = false;       // the current ended without cycling before the blend did ("jump")
  bool active_wrapped = false;  // the active sequence wrapped or reached its end in this step
  bool active_held = false;     // the active sequence sits at its end (played once, holding)
  // The active sequence's clock over this step as a linear frame count (wraps unrolled):
  // it went from active_from to active_to; a held sequence has active_from == active_to == L.
  int32_t active_sequence = -1;
  double active_from = 0.0, active_to = 0.0;
};

// The animation state of one character. Plain value (snapshots copy it bitwise).
struct Animator {
  Player current;
  Player following;
  Blend blend;
  // The frozen side of an interrupted blend: its bounds and horizontal centre (the pose itself is
  // the caller's frozen buffer).
  Aabb frozen_bounds;
  Vec3 frozen_centre{0.0f};

  // The player whose sequence the FSM state plays: following during a blend, else current.
  const Player& active() const { return blend.active ? following : current; }

  // Plays sequence `index` at once (no blend), from frame `at`.
  void play(std::span<const Sequence> seqs, int32_t index, double at = 0.0);

  // Starts a transition into sequence `to`, the following starting at frame `at` and the blend
  // already `at` frames in (a deterministic transition that began inside the last step).
  // `last_pose` is the last evaluated local pose (needed to freeze it when interrupting);
  // `frozen` the character's frozen-pose buffer. Returns false (nothing changes) under kWait while
  // a blend runs. A zero-frame blend switches at once.
  bool begin(std::span<const Sequence> seqs, int32_t to, const BlendParams& params, BlendPolicy policy,
             std::span<const Transform> last_pose, std::span<Transform> frozen, double at = 0.0,
             int32_t transition = -1);

  // Advances the clocks `frames` >= 0 playback frames (section comment for the rules).
  AnimatorStep advance(std::span<const Sequence> seqs, double frames);

  // Samples and blends the local pose now into `out`; `scratch` holds 1 pose (the following).
  // `back` > 0 evaluates the clocks that many frames earlier within their current sequences (an
  // observer's quantised clock, world.h sample_observed). Spans hold >= joints transforms.
  bool evaluate(std::span<const Sequence> seqs, std::span<const Transform> frozen, std::span<Transform> scratch,
                std::span<Transform> out, double back = 0.0) const;

  // The two sides of a running blend, unblended: the current side (or the frozen pose) into
  // `current_out`, the following side (positioning offset applied) into `following_out`; returns
  // the blend weight t at that time, or -1 (nothing written) when no blend runs. `back` as in
  // evaluate(). evaluate() is BlendJob(current_out, following_out, t).
  float evaluate_sides(std::span<const Sequence> seqs, std::span<const Transform> frozen,
                       std::span<Transform> current_out, std::span<Transform> following_out, double back = 0.0) const;

  // The model-space bounds of the current pose (union of both sides while blending, the
  // following's offset applied).
  Aabb bounds(std::span<const Sequence> seqs) const;
  // The pose-space horizontal centre of the pose now, as positioning uses it.
  Vec3 pose_centre(std::span<const Sequence> seqs) const;
};

// Pose-space horizontal centre of sequence s at frame p (the bounds' centre with z = 0).
Vec3 sequence_centre(const Sequence& s, double p);

// The paper's cross-fade on vertices: skins both model-space poses and lerps the positions,
// out = (1 - t) skin(a) + t skin(b). `palette` holds joints matrices, `scratch` and `out` the
// mesh's vertex count. Allocation-free; false when a span is too small.
bool crossfade_vertices(const Mesh& mesh, std::span<const Transform> model_a, std::span<const Transform> model_b,
                        float t, std::span<JointMatrix> palette, std::span<Vec3> scratch, std::span<Vec3> out);

}  // namespace guff::playback
