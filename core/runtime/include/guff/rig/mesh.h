#pragma once
// Mesh: the immutable skinned geometry of a character type, laid out for the skinning job.
//
// MD5 vertices reference ranges of weights that may be shared between vertices; the runtime mesh
// copies each vertex's weights next to each other so skinning streams through memory once.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/md5/md5.h"

namespace guff {

class Skeleton;

struct MeshSection {  // one "mesh { }" block of the md5mesh
  std::string shader;
  std::string name;  // the block's optional "name" line; empty when absent
  int first_vertex = 0;
  int num_vertices = 0;
  int first_triangle = 0;
  int num_triangles = 0;
};

// One skinning influence, pre-multiplied as Doom does: (bias * offset, bias). The skinned
// position of a vertex is sum over its influences of M_joint * (offset_times_bias, bias), where
// M_joint is the joint's model-space transform as a 3x4 matrix.
struct alignas(32) SkinInfluence {
  Vec4 weighted_offset{0.0f};  // xyz = bias * offset, w = bias
  int joint = 0;
};

class Mesh {
 public:
  // All vertices of all sections are concatenated in file order; triangle indices are global.
  static Result<std::shared_ptr<const Mesh>> build(const md5::MeshFile& mesh, const Skeleton& skeleton,
                                                   std::string_view file_name = {});

  int num_joints() const { return num_joints_; }
  int num_vertices() const { return static_cast<int>(uvs_.size()); }
  int num_triangles() const { return static_cast<int>(triangles_.size()); }
  int num_influences() const { return static_cast<int>(influences_.size()); }
  int max_influences_per_vertex() const { return max_influences_; }
  std::span<const MeshSection> sections() const { return sections_; }
  std::span<const Vec2> uvs() const { return uvs_; }
  std::span<const std::array<uint32_t, 3>> triangles() const { return triangles_; }
  // Influences of vertex v: influences()[influence_offsets()[v] .. influence_offsets()[v + 1]).
  std::span<const uint32_t> influence_offsets() const { return influence_offsets_; }
  std::span<const SkinInfluence> influences() const { return influences_; }
  // Positions skinned at the bind pose, and their bounds.
  std::span<const Vec3> bind_positions() const { return bind_positions_; }
  const Aabb& bind_bounds() const { return bind_bounds_; }

 private:
  Mesh() = default;
  std::vector<MeshSection> sections_;
  std::vector<Vec2> uvs_;
  std::vector<std::array<uint32_t, 3>> triangles_;
  std::vector<uint32_t> influence_offsets_;
  std::vector<SkinInfluence> influences_;
  std::vector<Vec3> bind_positions_;
  Aabb bind_bounds_;
  int max_influences_ = 0;
  int num_joints_ = 0;
};

}  // namespace guff
