// md5mesh version 10, in Doom 3's reading order (md5-format.md section 2), with every index and
// count checked (docs/md5.md lists the checks Doom does not make).

#include <cstdint>
#include <string>
#include <vector>

#include "guff/md5/md5.h"
#include "lexer.h"

namespace guff::md5 {

namespace {

using detail::Reader;
using detail::Where;

// Smallest number of bytes one item can take in a valid file; a count the rest of the text
// cannot hold at this rate is refused before anything is allocated.
constexpr std::int64_t kMinJointBytes = 17;   // a 0(0 0 0)(0 0 0)
constexpr std::int64_t kMinMeshBytes = 40;    // mesh{shader a numverts 0 numtris 0 numweights 0}
constexpr std::int64_t kMinVertBytes = 13;    // vert 0(0 0)0 1
constexpr std::int64_t kMinTriBytes = 11;     // tri 0 0 0 0
constexpr std::int64_t kMinWeightBytes = 18;  // weight 0 0 0(0 0 0)

std::string plural(int n, const char* one, const char* many) { return std::to_string(n) + ' ' + (n == 1 ? one : many); }


bool parse_joints(Reader& r, int num_joints, std::vector<MeshJoint>& joints) {
  if (!r.open_block("joints", "'joints' after numMeshes")) return false;
  joints.resize(static_cast<std::size_t>(num_joints));
  for (int i = 0; i < num_joints; ++i) {
    r.ctx = {"joint", i, num_joints, -1};
    MeshJoint& j = joints[static_cast<std::size_t>(i)];
    if (!detail::read_joint_name_and_parent(r, i, j.name, j.parent)) return false;
    if (!r.vec(j.position, "after joint parent index", "joint position") ||
        !r.vec(j.orientation, "after joint position", "joint orientation")) {
      return false;
    }
  }
  r.ctx = {};
  return r.close_block("joint", "numJoints", num_joints);
}

bool parse_part(Reader& r, int mesh_index, int num_meshes, int num_joints, MeshPart& part) {
  r.ctx = {"mesh", mesh_index, num_meshes, -1};
  if (!r.open_block("mesh", "'mesh' to start a mesh block")) return false;
  r.ctx = {nullptr, 0, 0, mesh_index};
  if (r.optional_keyword("name") && !r.name(part.name, "mesh name after 'name'")) return false;
  if (!r.keyword("shader", "'shader' in the mesh block") || !r.name(part.shader, "shader name after 'shader'")) {
    return false;
  }

  // ---- vertices
  int nv = 0;
  if (!r.keyed_count(nv, "numverts", "after the shader", "integer vertex count after 'numverts'", 0, kMinVertBytes)) {
    return false;
  }
  part.vertices.resize(static_cast<std::size_t>(nv));
  // Where each vertex's weight start was written: its range can only be checked once
  // numweights is known.
  std::vector<Where> start_at(static_cast<std::size_t>(nv));
  for (int i = 0; i < nv; ++i) {
    r.ctx = {"vert", i, nv, mesh_index};
    MeshVertex& v = part.vertices[static_cast<std::size_t>(i)];
    // Doom ignores this index; Guff requires it to be the line's position (this is what
    // keeps index-trusting loaders and hand-edited files honest).
    if (!r.item_index("vert", "integer vertex index after 'vert'", "vert index", i)) return false;
    if (!r.vec(v.uv, "before the texture coordinates", "texture coordinates") ||
        !r.integer(v.weight_start, "integer first weight index after the texture coordinates")) {
      return false;
    }
    start_at[static_cast<std::size_t>(i)] = r.last();
    if (v.weight_start < 0) {
      return r.fail_last("vertex " + std::to_string(i) + ": first weight index " + std::to_string(v.weight_start) +
                         " is negative");
    }
    if (!r.integer(v.weight_count, "integer weight count after the first weight index")) {
      return false;
    }
    if (v.weight_count <= 0) {
      return r.fail_last("vertex " + std::to_string(i) + " has weight count " + std::to_string(v.weight_count) +
                         " (every vertex needs >= 1 weight)");
    }
  }

  // ---- triangles
  r.ctx = {nullptr, 0, 0, mesh_index};
  int nt = 0;
  if (!r.keyed_count(nt, "numtris", "after the last vert (numverts is " + std::to_string(nv) + ")",
                     "integer triangle count after 'numtris'", 0, kMinTriBytes)) {
    return false;
  }
  part.triangles.resize(static_cast<std::size_t>(nt));
  for (int i = 0; i < nt; ++i) {
    r.ctx = {"tri", i, nt, mesh_index};
    if (!r.item_index("tri", "integer triangle index after 'tri'", "tri index", i)) return false;
    for (int k = 0; k < 3; ++k) {
      int& corner = part.triangles[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
      if (!r.integer(corner, "integer vertex index of a triangle corner")) return false;
      if (corner < 0 || corner >= nv) {
        return r.fail_last("triangle " + std::to_string(i) + ": vertex index " + std::to_string(corner) +
                           " is out of range (mesh has " + plural(nv, "vertex", "vertices") + ")");
      }
    }
  }

  // ---- weights
  r.ctx = {nullptr, 0, 0, mesh_index};
  int nw = 0;
  if (!r.keyed_count(nw, "numweights", "after the last tri (numtris is " + std::to_string(nt) + ")",
                     "integer weight count after 'numweights'", 0, kMinWeightBytes)) {
    return false;
  }
  const Where nw_at = r.last();
  part.weights.resize(static_cast<std::size_t>(nw));
  for (int i = 0; i < nw; ++i) {
    r.ctx = {"weight", i, nw, mesh_index};
    MeshWeight& w = part.weights[static_cast<std::size_t>(i)];
    if (!r.item_index("weight", "integer weight index after 'weight'", "weight index", i)) return false;
    if (!r.integer(w.joint, "integer joint index after the weight index")) return false;
    if (w.joint < 0 || w.joint >= num_joints) {
      return r.fail_last("weight " + std::to_string(i) + ": joint index " + std::to_string(w.joint) +
                         " is out of range (mesh has " + plural(num_joints, "joint", "joints") + ")");
    }
    if (!r.number(w.bias, "weight bias after the joint index") ||
        !r.vec(w.position, "after the weight bias", "weight position")) {
      return false;
    }
  }

  // An extra weight line is reported as such before the ranges are looked at.
  r.ctx = {nullptr, 0, 0, mesh_index};
  if (!r.at_punct('}')) {
    return r.fail_expected("'}' after the last weight (numweights is " + std::to_string(nw) + ")");
  }
  // ---- vertex weight ranges, now that numweights is known (Doom only warns here)
  for (int i = 0; i < nv; ++i) {
    const MeshVertex& v = part.vertices[static_cast<std::size_t>(i)];
    if (std::int64_t{v.weight_start} + v.weight_count > nw) {
      return r.fail_at(start_at[static_cast<std::size_t>(i)],
                       "vertex " + std::to_string(i) + ": weights " + std::to_string(v.weight_start) + ".." +
                           std::to_string(std::int64_t{v.weight_start} + v.weight_count - 1) +
                           " are out of range (mesh has " + plural(nw, "weight", "weights") + ", numweights at line " +
                           std::to_string(nw_at.line) + ")");
    }
  }

  return r.end_section();
}

bool parse_mesh_file(Reader& r, MeshFile& out) {
  if (!detail::read_header(r, out.commandline)) return false;
  int num_joints = 0;
  int num_meshes = 0;
  if (!r.keyed_count(num_joints, "numJoints", "after the commandline", "integer joint count after 'numJoints'", 1,
                     kMinJointBytes) ||
      !r.keyed_count(num_meshes, "numMeshes", "after numJoints", "integer mesh count after 'numMeshes'", 0,
                     kMinMeshBytes)) {
    return false;
  }
  if (!parse_joints(r, num_joints, out.joints)) return false;
  out.meshes.resize(static_cast<std::size_t>(num_meshes));
  for (int m = 0; m < num_meshes; ++m) {
    if (!parse_part(r, m, num_meshes, num_joints, out.meshes[static_cast<std::size_t>(m)])) {
      return false;
    }
  }
  // Like Doom, nothing after the last mesh block is read, but a further block (exporters that
  // forget to update numMeshes: Hell Knight variants with numMeshes 1 and 2 or 4 blocks) is worth
  // telling: its mesh is not drawn. Only its first token is looked at; what follows stays unread.
  if (r.optional_keyword("mesh")) {
    out.warnings.push_back(
        r.warning_at(r.last(), "mesh block ignored: numMeshes is " + std::to_string(num_meshes) +
                                   ", and Doom reads that many blocks and nothing after them (neither does Guff)"));
  }
  return true;
}

}  // namespace

Result<MeshFile> parse_mesh(std::string_view text, std::string_view file_name) {
  return detail::parse_file<MeshFile>(text, file_name, /*concatenate_strings=*/true, parse_mesh_file);
}

}  // namespace guff::md5
