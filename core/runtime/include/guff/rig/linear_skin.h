#pragma once
// LinearSkin: a mesh's MD5 skin converted to linear-blend skinning (LBS), the form GPU-skinning
// renderers take (up to four joints and weights per vertex, one bind-pose position, an inverse
// bind matrix per joint), and the measured error of that conversion. guffd serves it to clients
// (GetTypeAssets, docs/wire-format.md "Type assets").
//
// MD5 (Doom 3) skins a vertex with per-weight offsets o_i in the joints' spaces (SkinJob):
//     p  = sum_i b_i * M_i * o_i              b_i the biases, M_i joint i's model-space transform
// LBS skins one bind-pose position v through each joint's skinning matrix:
//     p' = sum_k w_k * M_k * inverse(B_k) * v B_k joint k's bind-pose model transform
// The conversion: v is Doom's bind-pose skin, sum_i b_i * B_i * o_i; the four largest biases (ties
// keep file order) are kept, renormalised to sum 1, sorted descending and padded with (joint 0,
// weight 0). The two formulas agree exactly when a vertex has at most four weights whose biases sum
// to 1 and every offset is o_i = inverse(B_i) * v (all its weights agree on where the vertex is in
// the bind pose). Otherwise p' - p depends on the pose: measure_conversion_error measures it.
//
// Deterministic: Doom's skin is computed here with the runtime's baseline (SSE2) skinning kernel,
// never the AVX2 + FMA one SkinJob may dispatch to, and the rest is plain float arithmetic, so a
// mesh gives bit-identical results on every x86-64 machine (guffd hashes them). Build-time code:
// everything allocates; LinearSkinJob::run is the allocation-free part.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"

namespace guff {

class Clip;
class Mesh;
class Skeleton;

// An affine transform as a 3x4 row-major matrix: p' = m * (p, 1), m[r][3] the translation.
struct Mat3x4 {
  float m[3][4];
};

Mat3x4 to_mat3x4(const Transform& x);
Mat3x4 operator*(const Mat3x4& a, const Mat3x4& b);
inline Vec3 transform_point(const Mat3x4& a, const Vec3& p) {
  return Vec3(a.m[0][0] * p.x + a.m[0][1] * p.y + a.m[0][2] * p.z + a.m[0][3],
              a.m[1][0] * p.x + a.m[1][1] * p.y + a.m[1][2] * p.z + a.m[1][3],
              a.m[2][0] * p.x + a.m[2][1] * p.y + a.m[2][2] * p.z + a.m[2][3]);
}

struct LinearSkin {
  static constexpr int kInfluences = 4;

  int num_joints = 0;
  // Per joint: inverse(B_j), model space -> joint space at the bind pose.
  std::vector<Mat3x4> inverse_bind;
  // Per vertex, in the mesh's vertex order (sections one after another):
  std::vector<Vec3> positions;  // Doom's bind-pose skin
  // Area-weighted bind-pose normals, SkinJob's convention: each triangle (a, b, c) adds
  // (c - a) x (b - a) (outward for Doom's clockwise front faces) to its three vertices, then each
  // sum is normalised; a vertex on no triangle, or whose sum is zero, gets (0, 0, 1).
  std::vector<Vec3> normals;
  std::vector<std::array<uint16_t, kInfluences>> joints;
  std::vector<Vec4> weights;   // w[0] >= w[1] >= w[2] >= w[3] >= 0, sum 1 (float rounding)
  int truncated_vertices = 0;  // vertices that had more than four weights (the smallest dropped)
};

// Converts `mesh` (built against `skeleton`). Fails when the skeleton has more than 65,536 joints
// (joint indices are 16 bits).
Result<LinearSkin> make_linear_skin(const Mesh& mesh, const Skeleton& skeleton);

// LBS: positions[v] = sum_k weights[v][k] * palette[joints[v][k]] * skin.positions[v], with
// palette[j] = to_mat3x4(model[j]) * inverse_bind[j] (caller-owned scratch). Style of jobs.h:
// run() checks validate() and returns false touching nothing when the inputs do not fit; it never
// allocates.
struct LinearSkinJob {
  const LinearSkin* skin = nullptr;
  std::span<const Transform> model;  // model-space pose, size >= joints
  std::span<Mat3x4> palette;         // scratch, size >= joints
  std::span<Vec3> positions;         // size >= vertices

  bool validate() const;
  bool run() const;
};

// The largest distance between LBS (LinearSkinJob) and Doom's skin (the runtime's skinning of the
// mesh with SkinJob's matrices, baseline kernel) over the bind pose and every keyframe of every
// clip (Clip::keyframe through LocalToModelJob, root transform identity).
struct ConversionError {
  float max_error = 0.0f;  // model units, Euclidean distance
  int poses = 0;           // the bind pose + the clips' keyframes
  int clips = 0;
  std::string worst_pose;  // "bind pose" or "clip NAME keyframe K"
  int worst_vertex = -1;   // -1 when the mesh has no vertex
};

// `clips` must be built against `skeleton`; null entries are skipped.
ConversionError measure_conversion_error(const LinearSkin& skin, const Mesh& mesh, const Skeleton& skeleton,
                                         std::span<const Clip* const> clips);

}  // namespace guff
