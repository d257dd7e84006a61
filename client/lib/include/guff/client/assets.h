#pragma once
// guff::client — a character type's assets for GPU skinning (rpc GetTypeAssets; the byte layout,
// the MD5 -> linear-blend conversion, its error and the hash are in docs/wire-format.md "Type
// assets"): fetched, every byte length checked, decoded into plain arrays a renderer uploads, and
// linear-blend skinning on the CPU for checking or software rendering.
//
// Plain values: a TypeAssets owns its arrays and may be copied or moved to any thread.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/client/connection.h"
#include "guff/v1/guff.pb.h"
#include "guff/wire/content_hash.h"

namespace guff::client {

// An affine transform, 3x4 row-major: p' = m * (p, 1); m[r][3] is the translation.
struct AffineMatrix {
  float m[3][4];
};

// One mesh section (a "mesh { }" block of the md5mesh), vertices in the type's vertex order.
struct AssetSection {
  std::string shader;
  std::string name;             // empty when the md5mesh gives none
  uint32_t first_vertex = 0;    // of the type's vertices (the POSE_VERTICES_* order)
  std::vector<Vec3> positions;  // bind pose, model space
  std::vector<Vec3> normals;    // unit, bind pose
  std::vector<Vec2> uvs;        // (s, t) as the md5mesh has them
  // Indices into this section's vertices; clockwise front faces (seen from outside, a -> b -> c
  // runs clockwise: the outward normal is (c - a) x (b - a)).
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<std::array<uint16_t, 4>> joints;  // joint indices, < num_joints
  std::vector<Vec4> weights;                    // sorted descending, sum 1, zero-padded
};

struct TypeAssets {
  std::string type;
  uint64_t content_hash = 0;
  int num_joints = 0;
  int num_vertices = 0;                    // the sections' vertices together
  std::vector<AffineMatrix> inverse_bind;  // per joint: model space -> joint space at the bind pose
  std::vector<AssetSection> sections;
  float max_conversion_error = 0.0f;  // model units, over what error_measured_over says
  std::string error_measured_over;
  // The clips payload when asked for (fetch with clips): what LocalSampler::add_type takes
  // (guff/client/sample_locally.h); empty otherwise.
  std::string clips;
};

// FNV-1a 64 of a reply's canonical bytes (docs/wire-format.md "Content hash"): what the server
// puts in content_hash (the one implementation, in guff::wire).
using guff::wire::type_assets_hash;

// Checks and decodes a full reply: every count against every byte length, sections contiguous
// from vertex 0, triangle and joint indices in range, finite values, the content hash. Fails,
// saying which section and field, on anything malformed (or on an `unchanged` reply).
Result<TypeAssets> decode_type_assets(const guff::v1::TypeAssets& reply);

// GetTypeAssets(type) with the connection's deadline and token, decoded. A gRPC error fails with
// its status code's name and message (NOT_FOUND for an unknown type, with a did-you-mean). With
// `clips` the reply also carries the type's clips payload (TypeAssets::clips; its content hash
// then covers them).
Result<TypeAssets> fetch_type_assets(const Connection& connection, std::string_view type, bool clips = false);

// Keeps `cache` current for `type`: when cache.type is `type` the request carries
// if_hash = cache.content_hash and an unchanged reply leaves the cache as it is (false);
// otherwise the fetched assets replace it (true). `clips` as for fetch_type_assets (a cache
// fetched without clips does not match the hash of a reply with them, and is replaced).
Result<bool> refresh_type_assets(const Connection& connection, std::string_view type, TypeAssets& cache,
                                 bool clips = false);

// Linear-blend skinning of every vertex: out[first_vertex + i] = sum_k w_k * M_j * inverse_bind[j]
// * positions[i] over the vertex's four (joint j, weight w_k), M_j = model_joints[j] (model space,
// as POSE_MODEL_F32 carries them). Allocation-free. False, writing nothing, when model_joints has
// fewer than num_joints entries or out fewer than num_vertices.
bool skin_vertices(const TypeAssets& assets, std::span<const Transform> model_joints, std::span<Vec3> out);

}  // namespace guff::client
