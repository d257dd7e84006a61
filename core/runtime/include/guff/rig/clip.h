#pragma once
// Clip: an immutable animation (one md5anim) as parent-relative keyframes, shared by every
// character that plays it.
//
// Positions along a clip are keyframe positions: a float in [0, num_frames - 1]; position 2.25 is
// a quarter of the way from keyframe 2 to keyframe 3. Keys are stored frame-major, so sampling at
// any position costs the same (O(1) random access).
//
// Root translation is re-based as Doom 3 does on load: each animated root translation component
// has the baseframe's value subtracted, and an unanimated one is 0. total_delta() is the root
// translation of the last frame (the root motion of one cycle). "The root" is joint 0; in a
// skeleton with several roots the others are not re-based and carry no root motion.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/md5/md5.h"

namespace guff {

class Skeleton;

class Clip {
 public:
  // Builds the clip; `skeleton` must match the anim (joint count, names in order, parents).
  static Result<std::shared_ptr<const Clip>> build(const md5::AnimFile& anim, const Skeleton& skeleton,
                                                   std::string name = {}, std::string_view file_name = {});
  // A clip from what another clip shows (clip_keys.cpp): every keyframe(f) (frame-major,
  // num_frames x skeleton joints), joint_flags() and frame_bounds(f); the copy samples bit for bit
  // like the original. How a client rebuilds a type's clips (guff/wire/anim_clips_codec.h). Fails
  // when the sizes do not fit the skeleton, flags exceed 63, the frame rate is not > 0 or a key
  // is not finite.
  static Result<std::shared_ptr<const Clip>> from_keys(std::string name, const Skeleton& skeleton, int frame_rate,
                                                       std::span<const Transform> keys, std::span<const uint8_t> flags,
                                                       std::span<const Aabb> bounds);

  const std::string& name() const { return name_; }
  int num_joints() const { return num_joints_; }
  int num_frames() const { return num_frames_; }
  int frame_rate() const { return frame_rate_; }
  // Duration of one pass in seconds: (num_frames - 1) / frame_rate (Doom gives the last frame no
  // display time of its own).
  float duration() const { return static_cast<float>(num_frames_ - 1) / static_cast<float>(frame_rate_); }
  float last_position() const { return static_cast<float>(num_frames_ - 1); }

  // Keyframe f's parent-relative pose: num_joints transforms.
  std::span<const Transform> keyframe(int f) const {
    return {keys_.data() + size_t(f) * size_t(num_joints_), size_t(num_joints_)};
  }
  // The joint's flags from the md5anim (which components the clip animates).
  std::span<const uint8_t> joint_flags() const { return flags_; }
  // The skeleton's roots (Skeleton::roots()): roots()[0] == 0.
  std::span<const int> roots() const { return roots_; }

  // The file's model-space bounds of keyframe f, and the bounds over the two keyframes around a
  // fractional position (their union: conservative at every in-between).
  const Aabb& frame_bounds(int f) const { return bounds_[size_t(f)]; }
  Aabb bounds_at(float position) const;
  // Joint 0's (re-based) translation at a position in [0, num_frames - 1]: the keyframes' lerp.
  Vec3 root_translation_at(float position) const;
  // Doom's answer to a bounds query (idMD5Anim::GetBounds): bounds_at(position) minus
  // root_translation_at(position), i.e. the box relative to the character's origin when the root
  // motion is taken out of the pose. Empty when the file's box is.
  Aabb origin_bounds_at(float position) const;
  // The model centre at a position: the centre of bounds_at(position).
  Vec3 centre_at(float position) const { return bounds_at(position).centre(); }
  // Root motion of one full pass (re-based root translation of the last keyframe).
  Vec3 total_delta() const { return total_delta_; }

 private:
  Clip() = default;
  std::string name_;
  int num_joints_ = 0;
  int num_frames_ = 0;
  int frame_rate_ = 24;
  std::vector<Transform> keys_;
  std::vector<uint8_t> flags_;
  std::vector<int> roots_;
  std::vector<Aabb> bounds_;
  Vec3 total_delta_{0.0f};
};

}  // namespace guff
