#include "type_assets.h"

#include <bit>
#include <vector>

#include "guff/rig/clip.h"
#include "guff/rig/linear_skin.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"
#include "guff/wire/anim_clips_codec.h"
#include "guff/wire/content_hash.h"

namespace guff::server {
namespace {

void put_u16(std::string& out, uint16_t v) {
  out.push_back(static_cast<char>(v & 0xffu));
  out.push_back(static_cast<char>(v >> 8));
}
void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
void put_f32(std::string& out, float v) { put_u32(out, std::bit_cast<uint32_t>(v)); }

// The distinct clips of the type's sequences, in sequence order.
std::vector<const Clip*> clips_of(const world::CharacterType& type) {
  std::vector<const Clip*> clips;
  for (const playback::Sequence& s : type.sequences()) {
    const Clip* c = &s.clip();
    bool seen = false;
    for (const Clip* k : clips) seen |= k == c;
    if (!seen) clips.push_back(c);
  }
  return clips;
}

}  // namespace

guff::v1::TypeAssets build_type_assets(const world::CharacterType& type) {
  guff::v1::TypeAssets out;
  out.set_type(type.name());
  const Skeleton& sk = type.skeleton();
  out.set_num_joints(static_cast<uint32_t>(sk.num_joints()));
  const Mesh* mesh = type.mesh();
  auto skin = mesh ? make_linear_skin(*mesh, sk) : Result<LinearSkin>(Error{"", 0, 0, "no mesh"});
  if (!skin.ok()) {
    // No geometry to serve; the skeleton's inverse bind matrices are still what a renderer of
    // joints needs.
    for (const Transform& b : sk.bind_model()) {
      const Mat3x4 m = to_mat3x4(inverse(b));
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) out.add_inverse_bind(m.m[r][c]);
    }
    out.set_error_measured_over(skin.error().message);
    out.set_content_hash(wire::type_assets_hash(out));
    return out;
  }
  for (const Mat3x4& m : skin->inverse_bind)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) out.add_inverse_bind(m.m[r][c]);
  out.set_num_vertices(static_cast<uint32_t>(mesh->num_vertices()));
  const auto triangles = mesh->triangles();
  const auto uvs = mesh->uvs();
  for (const MeshSection& sec : mesh->sections()) {
    guff::v1::TypeAssetsSection* s = out.add_sections();
    s->set_shader(sec.shader);
    s->set_name(sec.name);
    s->set_first_vertex(static_cast<uint32_t>(sec.first_vertex));
    s->set_num_vertices(static_cast<uint32_t>(sec.num_vertices));
    s->set_num_triangles(static_cast<uint32_t>(sec.num_triangles));
    const size_t nv = static_cast<size_t>(sec.num_vertices);
    std::string positions, normals, uv, tris, joints, weights;
    positions.reserve(12 * nv);
    normals.reserve(12 * nv);
    uv.reserve(8 * nv);
    joints.reserve(8 * nv);
    weights.reserve(16 * nv);
    tris.reserve(12 * static_cast<size_t>(sec.num_triangles));
    for (size_t i = 0; i < nv; ++i) {
      const size_t v = static_cast<size_t>(sec.first_vertex) + i;
      for (int c = 0; c < 3; ++c) put_f32(positions, skin->positions[v][c]);
      for (int c = 0; c < 3; ++c) put_f32(normals, skin->normals[v][c]);
      put_f32(uv, uvs[v].x);
      put_f32(uv, uvs[v].y);
      for (const uint16_t j : skin->joints[v]) put_u16(joints, j);
      for (int k = 0; k < 4; ++k) put_f32(weights, skin->weights[v][k]);
    }
    const uint32_t first = static_cast<uint32_t>(sec.first_vertex);
    for (int t = 0; t < sec.num_triangles; ++t)
      for (const uint32_t idx : triangles[static_cast<size_t>(sec.first_triangle + t)]) put_u32(tris, idx - first);
    s->set_positions(std::move(positions));
    s->set_normals(std::move(normals));
    s->set_uvs(std::move(uv));
    s->set_triangles(std::move(tris));
    s->set_joints(std::move(joints));
    s->set_weights(std::move(weights));
  }
  const std::vector<const Clip*> clips = clips_of(type);
  const ConversionError e = measure_conversion_error(*skin, *mesh, sk, clips);
  out.set_max_conversion_error(e.max_error);
  out.set_error_measured_over(
      "the bind pose and every keyframe of every clip of the type: " + std::to_string(e.clips) + " clips, " +
      std::to_string(e.poses) + " poses x " + std::to_string(mesh->num_vertices()) + " vertices (largest at " +
      e.worst_pose + ", vertex " + std::to_string(e.worst_vertex) + ")" +
      (skin->truncated_vertices > 0
           ? "; " + std::to_string(skin->truncated_vertices) + " vertices had more than 4 weights"
           : std::string()));
  out.set_content_hash(wire::type_assets_hash(out));
  return out;
}

guff::v1::TypeAssets with_type_clips(const guff::v1::TypeAssets& assets, const world::CharacterType& type) {
  guff::v1::TypeAssets out = assets;
  auto clips = net::encode_type_clips(type);
  if (!clips.ok()) return out;
  out.set_clips(std::move(*clips));
  out.set_content_hash(wire::type_assets_hash(out));
  return out;
}

}  // namespace guff::server
