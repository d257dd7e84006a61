#pragma once
// guff::client::TypeTable — a server's character types (ListTypesReply), checked once, with what
// decoding and skinning need derived from them: the bind pose in both spaces and the inverse bind
// transforms and matrices. docs/sdk.md "Decoding and interpolation".
//
// Contract:
// * build() checks every type (parents precede children, 7 bind_local floats per joint forming a
//   finite translation and a unit quaternion, one parent per joint name, a positive fps_ref, unique
//   type names) and fails with an Error naming the type and the field ("ListTypes: type 1
//   \"soldier\": parents[3] = 5 ...").
// * A TypeTable is immutable after build(): any number of threads may read one at once. Types do
//   not change while a server runs (docs/wire-format.md), so one table per connection suffices;
//   rebuild it after reconnecting to a server that may have restarted with other types.
// * Spaces and conventions are the wire's (docs/wire-format.md): Z up, model +X forward, joint
//   transforms are rotation then translation, model[j] = model[parent] * local[j].

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/v1/guff.pb.h"

namespace guff::client {

// A rigid transform as an affine matrix, 3 rows of 4 floats, ROW-major: row r is
// (R[r][0], R[r][1], R[r][2], t[r]) and p' = (dot(row0, (p, 1)), dot(row1, (p, 1)), dot(row2, (p, 1))).
// This is the compact GPU-skinning layout (three vec4 per joint). Read as column-major, as GLSL reads
// a uniform array, the same 12 floats are a `mat3x4` M (3 columns of vec4) with p' = vec4(p, 1) * M.
struct Mat3x4 {
  float m[12];
};

// A 4x4 affine matrix, COLUMN-major (OpenGL, GLSL `mat4`, glm::mat4 and Vulkan order): element
// (row r, column c) is m[4 * c + r], the translation is m[12], m[13], m[14], the bottom row is
// 0 0 0 1. Upload with glUniformMatrix4fv(location, n, GL_FALSE, m); p' = M * vec4(p, 1).
struct Mat4 {
  float m[16];
};

Mat3x4 to_mat3x4(const Transform& x);
Mat4 to_mat4(const Transform& x);

// One type as ListTypes describes it, checked, plus derived data. Indices in frames refer to the
// vectors here: CharacterFrame.state_index into states, sequence_index / following_index into
// sequences; joints are in skeleton order (parents[j] < j, -1 for a root).
struct TypeInfo {
  uint32_t index = 0;  // CharacterFrame.type_index of this type
  std::string name;
  double fps_ref = 0.0;
  uint32_t num_vertices = 0;  // the vertex formats' count (0: the server cannot skin this type)
  std::vector<std::string> joint_names;
  std::vector<int> parents;
  std::vector<Transform> bind_local;    // ListTypes bind_local (rotations normalised)
  std::vector<Transform> bind_model;    // bind_local composed down the hierarchy
  std::vector<Transform> inverse_bind;  // inverse(bind_model[j]): model space -> joint j's bind frame
  std::vector<Mat3x4> inverse_bind_3x4;
  std::vector<std::string> states;
  std::vector<std::string> sequences;
  std::vector<std::string> events;  // the names Command.event accepts

  size_t num_joints() const { return parents.size(); }
  // Index of the first entry with this name (case-sensitive), or -1.
  int joint(std::string_view name) const;
  int state(std::string_view name) const;
  int sequence(std::string_view name) const;
  int event(std::string_view name) const;
  // The name at an index, or "" when out of range (following_index -1 gives "").
  std::string_view state_name(int64_t index) const;
  std::string_view sequence_name(int64_t index) const;
};

class TypeTable {
 public:
  TypeTable() = default;  // empty: every type_index is out of range
  static Result<TypeTable> build(const guff::v1::ListTypesReply& reply);

  size_t size() const { return types_.size(); }
  std::span<const TypeInfo> types() const { return types_; }
  // The type a frame's type_index names, or null when it is out of range.
  const TypeInfo* at(uint32_t type_index) const { return type_index < types_.size() ? &types_[type_index] : nullptr; }
  // The type called `name`, or null.
  const TypeInfo* find(std::string_view name) const;
  // The largest joint and vertex counts over the types (for sizing buffers up front).
  size_t max_joints() const { return max_joints_; }
  size_t max_vertices() const { return max_vertices_; }

 private:
  std::vector<TypeInfo> types_;
  size_t max_joints_ = 0;
  size_t max_vertices_ = 0;
};

}  // namespace guff::client
