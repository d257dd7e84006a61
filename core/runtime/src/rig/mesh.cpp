#include "guff/rig/mesh.h"

#include "guff/jobs/jobs.h"
#include "guff/rig/skeleton.h"

namespace guff {

Result<std::shared_ptr<const Mesh>> Mesh::build(const md5::MeshFile& file, const Skeleton& skeleton,
                                                std::string_view file_name) {
  const auto fail = [&](std::string message) { return Error{std::string(file_name), 0, 0, std::move(message)}; };
  std::shared_ptr<Mesh> m(new Mesh());
  m->num_joints_ = skeleton.num_joints();
  size_t total_vertices = 0, total_triangles = 0, total_influences = 0;
  for (const md5::MeshPart& part : file.meshes) {
    total_vertices += part.vertices.size();
    total_triangles += part.triangles.size();
    for (const md5::MeshVertex& v : part.vertices) total_influences += size_t(v.weight_count);
  }
  if (total_vertices >= (size_t(1) << 31) || total_influences >= (size_t(1) << 31)) return fail("mesh is too large");
  m->uvs_.reserve(total_vertices);
  m->triangles_.reserve(total_triangles);
  m->influence_offsets_.reserve(total_vertices + 1);
  m->influences_.reserve(total_influences);
  m->influence_offsets_.push_back(0);

  for (size_t p = 0; p < file.meshes.size(); ++p) {
    const md5::MeshPart& part = file.meshes[p];
    const std::string where = "mesh " + std::to_string(p);
    MeshSection section;
    section.shader = part.shader;
    section.name = part.name;
    section.first_vertex = static_cast<int>(m->uvs_.size());
    section.num_vertices = static_cast<int>(part.vertices.size());
    section.first_triangle = static_cast<int>(m->triangles_.size());
    section.num_triangles = static_cast<int>(part.triangles.size());
    for (size_t vi = 0; vi < part.vertices.size(); ++vi) {
      const md5::MeshVertex& v = part.vertices[vi];
      if (v.weight_count <= 0 || v.weight_start < 0 ||
          size_t(v.weight_start) + size_t(v.weight_count) > part.weights.size())
        return fail(where + " vertex " + std::to_string(vi) + ": weights out of range");
      m->uvs_.push_back(v.uv);
      for (int k = 0; k < v.weight_count; ++k) {
        const md5::MeshWeight& w = part.weights[size_t(v.weight_start + k)];
        if (w.joint < 0 || w.joint >= skeleton.num_joints())
          return fail(where + " weight " + std::to_string(v.weight_start + k) + ": joint " + std::to_string(w.joint) +
                      " out of range");
        m->influences_.push_back(SkinInfluence{Vec4(w.position * w.bias, w.bias), w.joint});
      }
      m->max_influences_ = std::max(m->max_influences_, v.weight_count);
      m->influence_offsets_.push_back(static_cast<uint32_t>(m->influences_.size()));
    }
    for (size_t ti = 0; ti < part.triangles.size(); ++ti) {
      std::array<uint32_t, 3> tri{};
      for (int c = 0; c < 3; ++c) {
        const int idx = part.triangles[ti][size_t(c)];
        if (idx < 0 || size_t(idx) >= part.vertices.size())
          return fail(where + " triangle " + std::to_string(ti) + ": vertex " + std::to_string(idx) + " out of range");
        tri[size_t(c)] = static_cast<uint32_t>(section.first_vertex + idx);
      }
      m->triangles_.push_back(tri);
    }
    m->sections_.push_back(std::move(section));
  }

  // Bind-pose positions through the same skinning job the runtime uses.
  m->bind_positions_.resize(total_vertices);
  std::vector<JointMatrix> palette(size_t(skeleton.num_joints()));
  SkinJob job;
  job.mesh = m.get();
  job.model = skeleton.bind_model();
  job.palette = palette;
  job.positions = m->bind_positions_;
  if (!job.run()) return fail("bind-pose skinning failed");
  for (const Vec3& p : m->bind_positions_) m->bind_bounds_.add(p);
  return std::shared_ptr<const Mesh>(std::move(m));
}

}  // namespace guff
