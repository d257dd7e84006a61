// Clip::from_keys (guff/rig/clip.h): a clip rebuilt from what another clip shows through its public
// API, for clients that sample a server's clips (guff/wire/anim_clips_codec.h).
#include <cmath>

#include "guff/rig/clip.h"
#include "guff/rig/skeleton.h"

namespace guff {

Result<std::shared_ptr<const Clip>> Clip::from_keys(std::string name, const Skeleton& skeleton, int frame_rate,
                                                    std::span<const Transform> keys, std::span<const uint8_t> flags,
                                                    std::span<const Aabb> bounds) {
  const auto fail = [&](const std::string& what) { return Error{name, 0, 0, what}; };
  const size_t nj = size_t(skeleton.num_joints());
  if (frame_rate <= 0) return fail("a clip needs a frame rate > 0");
  if (nj == 0 || keys.empty() || keys.size() % nj != 0)
    return fail(std::to_string(keys.size()) + " keys are not whole keyframes of " + std::to_string(nj) + " joints");
  const size_t nf = keys.size() / nj;
  if (flags.size() != nj)
    return fail("joint flags for " + std::to_string(flags.size()) + " of " + std::to_string(nj) + " joints");
  if (bounds.size() != nf)
    return fail("bounds for " + std::to_string(bounds.size()) + " of " + std::to_string(nf) + " keyframes");
  for (const uint8_t f : flags)
    if (f > 63) return fail("joint flags above 63");
  for (const Transform& k : keys)
    for (const float v :
         {k.translation.x, k.translation.y, k.translation.z, k.rotation.x, k.rotation.y, k.rotation.z, k.rotation.w})
      if (!std::isfinite(v)) return fail("a key that is not finite");
  std::shared_ptr<Clip> c(new Clip());
  c->name_ = std::move(name);
  c->num_joints_ = static_cast<int>(nj);
  c->num_frames_ = static_cast<int>(nf);
  c->frame_rate_ = frame_rate;
  c->keys_.assign(keys.begin(), keys.end());
  c->flags_.assign(flags.begin(), flags.end());
  c->roots_.assign(skeleton.roots().begin(), skeleton.roots().end());
  c->bounds_.assign(bounds.begin(), bounds.end());
  c->total_delta_ = c->keys_[(nf - 1) * nj].translation;  // as build(): the last keyframe's root translation
  return std::shared_ptr<const Clip>(std::move(c));
}

}  // namespace guff
