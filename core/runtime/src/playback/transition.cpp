#include "guff/playback/transition.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "guff/base/assert.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"

namespace guff::playback {
namespace {

constexpr double kEps = 1e-9;

Vec3 horizontal(Vec3 v) { return Vec3(v.x, v.y, 0.0f); }

// A clock `back` frames earlier within the same sequence: wraps for a cycling one, else clamps.
double earlier(const Sequence& s, double frame, double back, bool may_cycle) {
  if (!(back > 0.0)) return frame;
  double p = frame - back;
  const double length = static_cast<double>(s.length());
  if (p < 0.0) p = (may_cycle && length > 0.0) ? p + length : 0.0;
  return std::max(p, 0.0);
}

// Samples one side into `out`; with root motion the root (joint 0) keeps its place (Doom: the
// translation goes to the character instead). The positioning offset moves the whole model, so
// it goes to every root (other roots carry no root motion).
void sample_side(const Sequence& s, double frame, Vec3 offset, std::span<Transform> out) {
  // The callers checked out's size and the frame is finite (a restored one was checked too): a
  // job that refuses here would leave a stale pose behind and out[0] below could be out of range.
  const bool sampled = SampleJob{&s.clip(), s.keyframe_position(frame), out}.run();
  GUFF_ASSERT(sampled && !out.empty());
  if (s.root_motion()) out[0].translation = Vec3(0.0f);
  for (const int r : s.clip().roots()) out[size_t(r)].translation += offset;
}

Aabb shifted(Aabb b, Vec3 d) {
  if (!b.empty()) {
    b.min += d;
    b.max += d;
  }
  return b;
}

}  // namespace

Vec3 sequence_centre(const Sequence& s, double p) {
  const Aabb b = s.bounds(p);
  return b.empty() ? Vec3(0.0f) : horizontal(b.centre());
}

void Animator::play(std::span<const Sequence> seqs, int32_t index, double at) {
  current.start(index, seqs[size_t(index)], at);
  following = Player{};
  blend = Blend{};
}

bool Animator::begin(std::span<const Sequence> seqs, int32_t to, const BlendParams& params, BlendPolicy policy,
                     std::span<const Transform> last_pose, std::span<Transform> frozen, double at, int32_t transition) {
  if (blend.active && policy == BlendPolicy::kWait) return false;
  bool from_frozen = false;
  Vec3 ca{0.0f};
  if (blend.active) {
    // Interruption: the blended pose as it is now becomes the (static) current side.
    const size_t n = std::min(last_pose.size(), frozen.size());
    std::memcpy(frozen.data(), last_pose.data(), n * sizeof(Transform));
    frozen_bounds = bounds(seqs);
    frozen_centre = pose_centre(seqs);
    ca = frozen_centre;
    current = following;  // names what was being blended into; never advanced while frozen
    from_frozen = true;
  } else {
    ca = sequence_centre(seqs[size_t(current.sequence)], current.frame);
  }
  const Sequence& f = seqs[size_t(to)];
  following.start(to, f, at);
  blend = Blend{};
  blend.active = true;
  blend.frozen = from_frozen;
  blend.params = params;
  blend.elapsed = at;
  blend.transition = transition;
  // Eq. 2 on the horizontal plane: the following's centre is moved onto the current's.
  blend.offset = params.positioning ? ca - sequence_centre(f, following.frame) : Vec3(0.0f);
  return true;
}

AnimatorStep Animator::advance(std::span<const Sequence> seqs, double frames) {
  AnimatorStep step;
  if (!blend.active) {
    const Sequence& s = seqs[size_t(current.sequence)];
    const double length = static_cast<double>(s.length());
    step.active_sequence = current.sequence;
    step.active_from = current.frame;
    const bool was_ended = current.ended;
    const Advance a = current.advance(s, frames, s.cycles());
    step.active_to = current.frame + static_cast<double>(a.wraps) * length;
    step.root_delta = a.root_delta;
    step.active_wrapped = a.wraps > 0 || a.ended_now;
    step.active_held = current.ended;
    if (was_ended) step.active_from = step.active_to = length;
    return step;
  }
  const Sequence& fs = seqs[size_t(following.sequence)];
  const float t0 = blend.weight();
  Advance a{};
  if (!blend.frozen) a = current.advance(seqs[size_t(current.sequence)], frames, blend.params.current_cycles);
  step.active_sequence = following.sequence;
  step.active_from = following.frame;
  const bool was_ended = following.ended;
  const Advance f = following.advance(fs, frames, blend.params.following_cycles);
  step.active_to = following.frame + static_cast<double>(f.wraps) * static_cast<double>(fs.length());
  step.active_wrapped = f.wraps > 0 || f.ended_now;
  step.active_held = following.ended;
  if (was_ended) step.active_from = step.active_to = static_cast<double>(fs.length());
  blend.elapsed = std::min(blend.elapsed + frames, static_cast<double>(std::max(blend.params.blend_frames, 0)));
  const float t1 = blend.weight();
  // Root motion blended like the poses (Doom blends deltas with the channel weights); the
  // interval's mid weight stands for the weight over the step.
  const float tm = 0.5f * (t0 + t1);
  step.root_delta = (1.0f - tm) * a.root_delta + tm * f.root_delta;
  const bool done = blend.elapsed + kEps >= static_cast<double>(blend.params.blend_frames);
  // The current may not cycle and has run out before the blend did: the paper's "goes smoothly
  // then suddenly jumps" -- the blend stops and the following takes over at once.
  const bool cut = !done && a.ended_now;
  if (done || cut) {
    step.blend_finished = true;
    step.blend_cut = cut;
    step.folded_offset = blend.offset;
    current = following;
    following = Player{};
    blend = Blend{};
  }
  return step;
}

bool Animator::evaluate(std::span<const Sequence> seqs, std::span<const Transform> frozen, std::span<Transform> scratch,
                        std::span<Transform> out, double back) const {
  if (current.sequence < 0) return false;
  if (!blend.active) {
    const Sequence& s = seqs[size_t(current.sequence)];
    if (out.size() < size_t(s.clip().num_joints())) return false;
    sample_side(s, earlier(s, current.frame, back, s.cycles() && !current.ended), Vec3(0.0f), out);
    return true;
  }
  const float t = evaluate_sides(seqs, frozen, out, scratch, back);
  if (t < 0.0f) return false;
  const size_t n = size_t(seqs[size_t(following.sequence)].clip().num_joints());
  return BlendJob{out.first(n), scratch.first(n), t, out.first(n)}.run();
}

float Animator::evaluate_sides(std::span<const Sequence> seqs, std::span<const Transform> frozen,
                               std::span<Transform> current_out, std::span<Transform> following_out,
                               double back) const {
  if (current.sequence < 0 || !blend.active) return -1.0f;
  const Sequence& fs = seqs[size_t(following.sequence)];
  const size_t n = size_t(fs.clip().num_joints());
  if (current_out.size() < n || following_out.size() < n) return -1.0f;
  if (blend.frozen) {
    if (frozen.size() < n) return -1.0f;
    std::memcpy(current_out.data(), frozen.data(), n * sizeof(Transform));
  } else {
    const Sequence& cs = seqs[size_t(current.sequence)];
    sample_side(cs, earlier(cs, current.frame, back, blend.params.current_cycles && !current.ended), Vec3(0.0f),
                current_out);
  }
  sample_side(fs, earlier(fs, following.frame, back, blend.params.following_cycles && !following.ended), blend.offset,
              following_out);
  float t = blend.weight();
  if (back > 0.0 && blend.params.blend_frames > 0)
    t = static_cast<float>(std::clamp((blend.elapsed - back) / blend.params.blend_frames, 0.0, 1.0));
  return t;
}

Aabb Animator::bounds(std::span<const Sequence> seqs) const {
  if (current.sequence < 0) return {};
  if (!blend.active) return seqs[size_t(current.sequence)].bounds(current.frame);
  Aabb b = blend.frozen ? frozen_bounds : seqs[size_t(current.sequence)].bounds(current.frame);
  b.add(shifted(seqs[size_t(following.sequence)].bounds(following.frame), blend.offset));
  return b;
}

Vec3 Animator::pose_centre(std::span<const Sequence> seqs) const {
  if (current.sequence < 0) return Vec3(0.0f);
  if (!blend.active) return sequence_centre(seqs[size_t(current.sequence)], current.frame);
  const Vec3 ca = blend.frozen ? frozen_centre : sequence_centre(seqs[size_t(current.sequence)], current.frame);
  const Vec3 cf = sequence_centre(seqs[size_t(following.sequence)], following.frame) + blend.offset;
  const float t = blend.weight();
  return (1.0f - t) * ca + t * cf;
}

bool crossfade_vertices(const Mesh& mesh, std::span<const Transform> model_a, std::span<const Transform> model_b,
                        float t, std::span<JointMatrix> palette, std::span<Vec3> scratch, std::span<Vec3> out) {
  const size_t nv = size_t(mesh.num_vertices());
  if (scratch.size() < nv || out.size() < nv) return false;
  if (!SkinJob{&mesh, model_a, palette, scratch.first(nv), {}}.run()) return false;
  if (!SkinJob{&mesh, model_b, palette, out.first(nv), {}}.run()) return false;
  for (size_t i = 0; i < nv; ++i) out[i] = (1.0f - t) * scratch[i] + t * out[i];
  return true;
}

}  // namespace guff::playback
