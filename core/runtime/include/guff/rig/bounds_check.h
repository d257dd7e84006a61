#pragma once
// Keyframe vertices against the md5anim's own boxes (issue 14 item 3).
//
// Doom 3 (and Guff's World) cull and collide with the file's box of the frame: as stored for a
// character that keeps the root in its pose, minus the root's re-based translation when root motion
// is taken out (Clip::origin_bounds_at, Doom's idMD5Anim::GetBounds). Either way the box and the
// vertices shift together, so the test is the same: Guff skins each keyframe as it poses it (root
// re-based, root kept in the pose: what `guff inspect` prints) and measures how far the vertices lie
// outside the file's box of that keyframe. Exporters get this wrong (degenerate boxes with
// min.x == max.x; boxes not updated after a clip was edited); the file still loads as Doom loads
// it, with a warning.

#include <string_view>
#include <vector>

#include "guff/base/result.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"

namespace guff {

// A vertex may lie this far outside the box before it counts: kBoundsToleranceAbsolute plus
// kBoundsToleranceRelative times the largest side of the mesh's bind-pose box (exporters print
// 6 decimals; 1% of the model's size is far below anything culling would notice). The shipped
// Bob.md5anim (Blender export) is over it: its Y ranges miss the mesh by up to 1.15 units of an
// 86-unit model on 6 of 140 keyframes (tolerance 0.86), so it loads with a warning.
inline constexpr float kBoundsToleranceAbsolute = 0.01f;
inline constexpr float kBoundsToleranceRelative = 0.01f;

struct KeyframeBoundsCheck {
  float tolerance = 0.0f;       // the tolerance used, model units
  int frames_outside = 0;       // keyframes with a vertex farther than `tolerance` outside their box
  int worst_frame = -1;         // the keyframe with the farthest vertex (-1: none is outside)
  int worst_vertex = -1;        // that vertex (Mesh order: file order over all mesh blocks)
  float worst_distance = 0.0f;  // how far outside, model units (largest excess over the three axes)
  Vec3 worst_position{0.0f};    // where that vertex is
};

// Skins every keyframe of `clip` with `model` (which it must fit). A model without a mesh, or a
// mesh without vertices, gives frames_outside 0. Allocates its scratch; not for the hot path.
KeyframeBoundsCheck check_keyframe_bounds(const Model& model, const Clip& clip);

// check_keyframe_bounds as loading warnings: none when every keyframe fits, else one naming the
// worst keyframe's bounds line in `anim` (parsed from `file_name`; line 0 when `anim` was made in
// code), the distance, the tolerance and how many keyframes are affected.
std::vector<Warning> keyframe_bounds_warnings(const Model& model, const Clip& clip, const md5::AnimFile& anim,
                                              std::string_view file_name);

}  // namespace guff
