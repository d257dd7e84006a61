#include "guff/client/assets.h"

#include <bit>
#include <cmath>

namespace guff::client {
namespace {

uint32_t load_u32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
}
uint16_t load_u16(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return static_cast<uint16_t>(b[0] | b[1] << 8);
}
float load_f32(const char* p) { return std::bit_cast<float>(load_u32(p)); }

Error fail(const guff::v1::TypeAssets& reply, const std::string& what) {
  return Error{"", 0, 0, "GetTypeAssets \"" + reply.type() + "\": " + what};
}

// "positions: 100 bytes, expected 12 x 9 = 108" when the size is wrong, else "".
std::string length_problem(const char* field, const std::string& bytes, size_t stride, size_t count) {
  if (bytes.size() == stride * count) return {};
  return std::string(field) + ": " + std::to_string(bytes.size()) + " bytes, expected " + std::to_string(stride) +
         " x " + std::to_string(count) + " = " + std::to_string(stride * count);
}

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

Result<guff::v1::TypeAssets> call(const Connection& connection, std::string_view type, const uint64_t* if_hash,
                                  bool clips) {
  guff::v1::GetTypeAssetsRequest req;
  req.set_type(std::string(type));
  req.set_clips(clips);
  if (if_hash != nullptr) req.set_if_hash(*if_hash);
  guff::v1::TypeAssets reply;
  const auto ctx = connection.context();
  const grpc::Status s = connection.stub().GetTypeAssets(ctx.get(), req, &reply);
  if (!s.ok()) return Error{"", 0, 0, "GetTypeAssets \"" + std::string(type) + "\": " + status_text(s)};
  return reply;
}

}  // namespace

Result<TypeAssets> decode_type_assets(const guff::v1::TypeAssets& reply) {
  if (reply.unchanged()) return fail(reply, "the reply says unchanged: it carries no assets");
  if (reply.type().empty()) return fail(reply, "no type name");
  TypeAssets out;
  out.type = reply.type();
  out.content_hash = reply.content_hash();
  out.num_joints = static_cast<int>(reply.num_joints());
  out.num_vertices = static_cast<int>(reply.num_vertices());
  out.max_conversion_error = reply.max_conversion_error();
  out.error_measured_over = reply.error_measured_over();
  out.clips = reply.clips();  // checked (layout, hash) by whoever decodes it: LocalSampler::add_type
  if (reply.num_joints() > 65536u || reply.num_vertices() > (1u << 30))
    return fail(reply, "implausible counts: " + std::to_string(reply.num_joints()) + " joints, " +
                           std::to_string(reply.num_vertices()) + " vertices");
  if (!std::isfinite(out.max_conversion_error) || out.max_conversion_error < 0.0f)
    return fail(reply, "max_conversion_error is not a finite non-negative number");
  const size_t nj = reply.num_joints();
  if (size_t(reply.inverse_bind_size()) != 12 * nj)
    return fail(reply, "inverse_bind: " + std::to_string(reply.inverse_bind_size()) + " floats, expected 12 x " +
                           std::to_string(nj));
  out.inverse_bind.resize(nj);
  for (size_t j = 0; j < nj; ++j)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        const float f = reply.inverse_bind(static_cast<int>(12 * j + size_t(4 * r + c)));
        if (!std::isfinite(f)) return fail(reply, "inverse_bind of joint " + std::to_string(j) + " is not finite");
        out.inverse_bind[j].m[r][c] = f;
      }

  uint32_t next_vertex = 0;
  for (int si = 0; si < reply.sections_size(); ++si) {
    const guff::v1::TypeAssetsSection& s = reply.sections(si);
    const std::string where = "section " + std::to_string(si) + " (\"" + s.shader() + "\"): ";
    if (s.first_vertex() != next_vertex)
      return fail(reply, where + "first_vertex " + std::to_string(s.first_vertex()) + ", expected " +
                             std::to_string(next_vertex) + " (sections are contiguous)");
    const size_t nv = s.num_vertices(), nt = s.num_triangles();
    if (nv > reply.num_vertices() - next_vertex)
      return fail(reply, where + std::to_string(nv) + " vertices overrun num_vertices " +
                             std::to_string(reply.num_vertices()));
    for (const std::string& problem :
         {length_problem("positions", s.positions(), 12, nv), length_problem("normals", s.normals(), 12, nv),
          length_problem("uvs", s.uvs(), 8, nv), length_problem("triangles", s.triangles(), 12, nt),
          length_problem("joints", s.joints(), 8, nv), length_problem("weights", s.weights(), 16, nv)})
      if (!problem.empty()) return fail(reply, where + problem);
    AssetSection a;
    a.shader = s.shader();
    a.name = s.name();
    a.first_vertex = s.first_vertex();
    a.positions.resize(nv);
    a.normals.resize(nv);
    a.uvs.resize(nv);
    a.joints.resize(nv);
    a.weights.resize(nv);
    a.triangles.resize(nt);
    for (size_t v = 0; v < nv; ++v) {
      const char* p = s.positions().data() + 12 * v;
      const char* n = s.normals().data() + 12 * v;
      a.positions[v] = Vec3(load_f32(p), load_f32(p + 4), load_f32(p + 8));
      a.normals[v] = Vec3(load_f32(n), load_f32(n + 4), load_f32(n + 8));
      const char* t = s.uvs().data() + 8 * v;
      a.uvs[v] = Vec2(load_f32(t), load_f32(t + 4));
      if (!finite(a.positions[v]) || !finite(a.normals[v]) || !std::isfinite(a.uvs[v].x) || !std::isfinite(a.uvs[v].y))
        return fail(reply, where + "vertex " + std::to_string(v) + " is not finite");
      for (size_t k = 0; k < 4; ++k) {
        a.joints[v][k] = load_u16(s.joints().data() + 8 * v + 2 * k);
        a.weights[v][glm::length_t(k)] = load_f32(s.weights().data() + 16 * v + 4 * k);
        const float w = a.weights[v][glm::length_t(k)];
        if (a.joints[v][k] >= nj || !std::isfinite(w) || w < 0.0f)
          return fail(reply, where + "vertex " + std::to_string(v) + " influence " + std::to_string(k) + ": joint " +
                                 std::to_string(a.joints[v][k]) + " of " + std::to_string(nj) + ", weight " +
                                 std::to_string(w));
      }
    }
    for (size_t t = 0; t < nt; ++t)
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t idx = load_u32(s.triangles().data() + 12 * t + 4 * c);
        if (idx >= nv)
          return fail(reply, where + "triangle " + std::to_string(t) + " vertex " + std::to_string(idx) + " of " +
                                 std::to_string(nv));
        a.triangles[t][c] = idx;
      }
    next_vertex += static_cast<uint32_t>(nv);
    out.sections.push_back(std::move(a));
  }
  if (next_vertex != reply.num_vertices())
    return fail(reply, "the sections hold " + std::to_string(next_vertex) + " vertices, num_vertices says " +
                           std::to_string(reply.num_vertices()));
  if (type_assets_hash(reply) != reply.content_hash())
    return fail(reply, "content_hash does not match the reply's bytes (corrupted or not guff.type-assets.v1)");
  return out;
}

Result<TypeAssets> fetch_type_assets(const Connection& connection, std::string_view type, bool clips) {
  auto reply = call(connection, type, nullptr, clips);
  if (!reply.ok()) return reply.error();
  return decode_type_assets(*reply);
}

Result<bool> refresh_type_assets(const Connection& connection, std::string_view type, TypeAssets& cache, bool clips) {
  const bool cached = cache.type == type;
  auto reply = call(connection, type, cached ? &cache.content_hash : nullptr, clips);
  if (!reply.ok()) return reply.error();
  if (reply->unchanged()) {
    if (!cached || reply->content_hash() != cache.content_hash)
      return fail(*reply, "unchanged reply for a hash the client did not send");
    return false;
  }
  auto decoded = decode_type_assets(*reply);
  if (!decoded.ok()) return decoded.error();
  cache = std::move(*decoded);
  return true;
}

bool skin_vertices(const TypeAssets& assets, std::span<const Transform> model_joints, std::span<Vec3> out) {
  if (model_joints.size() < size_t(assets.num_joints) || out.size() < size_t(assets.num_vertices)) return false;
  for (const AssetSection& s : assets.sections) {
    for (size_t i = 0; i < s.positions.size(); ++i) {
      const Vec3& p = s.positions[i];
      Vec3 acc(0.0f);
      for (size_t k = 0; k < 4; ++k) {
        const float w = s.weights[i][glm::length_t(k)];
        if (w == 0.0f) continue;
        const size_t j = s.joints[i][k];
        const auto& b = assets.inverse_bind[j].m;
        // Into the joint's space at the bind pose, then out of it at this pose.
        const Vec3 q(b[0][0] * p.x + b[0][1] * p.y + b[0][2] * p.z + b[0][3],
                     b[1][0] * p.x + b[1][1] * p.y + b[1][2] * p.z + b[1][3],
                     b[2][0] * p.x + b[2][1] * p.y + b[2][2] * p.z + b[2][3]);
        acc += w * transform_point(model_joints[j], q);
      }
      out[s.first_vertex + i] = acc;
    }
  }
  return true;
}

}  // namespace guff::client
