#pragma once
// The hot-path jobs. Each is a plain struct of inputs and caller-owned output spans, in the style
// of ozz-animation: fill the fields, call run(). run() checks validate() first and returns false
// (touching nothing) when the inputs do not fit; it never allocates and never throws.
//
// Poses are spans of guff::Transform, one per joint, parent-relative ("local") or model space.

#include <cstdint>
#include <span>

#include "guff/base/math.h"

namespace guff {

class Clip;
class Skeleton;
class Mesh;

// Samples a clip at a fractional keyframe position: translations lerp, rotations shortest-path
// slerp between keyframes floor(position) and floor(position) + 1. Positions outside
// [0, num_frames - 1] are clamped; NaN is invalid.
struct SampleJob {
  const Clip* clip = nullptr;
  float position = 0.0f;
  std::span<Transform> output;  // local pose, size >= clip->num_joints()

  bool validate() const;
  bool run() const;
};

// Blends two local poses: output = (1 - weight) * a + weight * b (lerp + shortest-path slerp).
// weight in [0, 1]; output may alias a or b.
struct BlendJob {
  std::span<const Transform> a;
  std::span<const Transform> b;
  float weight = 0.0f;
  std::span<Transform> output;  // size >= a.size() == b.size()

  bool validate() const;
  bool run() const;
};

// Concatenates a local pose down the hierarchy into model space: model[i] = model[parent] * local[i].
// Roots (joint 0 and any other joint without a parent) take their local transform as their model
// one, after the optional `root` transform (use it for a world or positioning offset).
struct LocalToModelJob {
  const Skeleton* skeleton = nullptr;
  std::span<const Transform> local;  // size >= joints
  std::span<Transform> model;        // size >= joints; must not alias local
  Transform root{};

  bool validate() const;
  bool run() const;
};

// A joint's model-space transform as a column-major affine matrix: cols[0..2] are the rotated
// axes, cols[3] the translation (w components are 0). One cache line per joint.
struct alignas(64) JointMatrix {
  float cols[4][4];
};

// Skins the mesh with Doom's formula p = sum bias * (J.position + J.rotation * offset) over the
// model-space pose. Optional: normals, computed from the skinned triangles (area-weighted, for
// Doom's clockwise-front winding) and normalised. `palette` is caller-owned scratch, one matrix
// per joint.
struct SkinJob {
  const Mesh* mesh = nullptr;
  std::span<const Transform> model;  // model-space pose, size >= joints
  std::span<JointMatrix> palette;    // scratch, size >= joints
  std::span<Vec3> positions;         // size >= mesh->num_vertices()
  std::span<Vec3> normals;           // empty: not computed; else size >= num_vertices()

  bool validate() const;
  bool run() const;
};

// Writes the 3x4 matrices of a model-space pose.
void to_matrices(std::span<const Transform> model, std::span<JointMatrix> out);

}  // namespace guff
