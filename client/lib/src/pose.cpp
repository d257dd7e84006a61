#include "guff/client/pose.h"

#include <cmath>

#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"

namespace guff::client {
namespace {

using guff::v1::PoseFormat;

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const Transform& x) {
  return finite(x.translation) && std::isfinite(x.rotation.x) && std::isfinite(x.rotation.y) &&
         std::isfinite(x.rotation.z) && std::isfinite(x.rotation.w);
}

bool parents_fit(std::span<const int> parents, size_t n) {
  if (parents.size() != n) return false;
  for (size_t j = 0; j < n; ++j)
    if (parents[j] < -1 || parents[j] >= static_cast<int>(j)) return false;
  return true;
}

bool known_format(int f) { return guff::v1::PoseFormat_IsValid(f); }

}  // namespace

const char* to_string(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kUnknownType: return "type_index is not a type of the server (ListTypes)";
    case DecodeStatus::kNoJoints: return "the frame's format carries no joints";
    case DecodeStatus::kNoVertices: return "the frame's format carries no vertices (or the type has no mesh)";
    case DecodeStatus::kMalformed: return "the pose does not have its format's layout for the type";
    case DecodeStatus::kNonFinite: return "the decoded pose holds a NaN or an infinity";
    case DecodeStatus::kUnknownFormat: return "unknown pose format";
    case DecodeStatus::kBadBuffer: return "the output buffer does not hold the type's joint or vertex count";
    case DecodeStatus::kNeedsBaseline: return "a delta record: the frame was not resolved against its baselines";
  }
  return "unknown decode status";
}

Transform world_transform(const guff::v1::CharacterFrame& c) {
  return Transform{Vec3(c.position().x(), c.position().y(), c.position().z()), net::rotation_of_heading(c.heading())};
}

DecodeStatus decode_local(const TypeInfo& type, const guff::v1::CharacterFrame& c, std::span<Transform> local) {
  if (local.size() != type.num_joints()) return DecodeStatus::kBadBuffer;
  const int format = static_cast<int>(c.format());
  if (!known_format(format)) return DecodeStatus::kUnknownFormat;
  bool ok = false;
  switch (c.format()) {
    case guff::v1::POSE_LOCAL_F32: ok = net::decode_joints_f32(c.pose(), local); break;
    case guff::v1::POSE_MODEL_F32:
      ok = net::decode_joints_f32(c.pose(), local);
      // Checked before the conversion, which would spread a NaN over the joint's children.
      for (size_t j = 0; ok && j < local.size(); ++j)
        if (!finite(local[j])) return DecodeStatus::kNonFinite;
      if (ok) model_to_local(type.parents, local, local);
      break;
    case guff::v1::POSE_JOINTS_QUANTIZED: ok = net::decode_joints_quantized(c.pose(), type.bind_local, local); break;
    case guff::v1::POSE_JOINTS_QUANTIZED_DELTA: {
      // Keys only: a delta needs the stream's baselines (DeltaResolver, guff/client/delta.h, which a
      // Subscription applies to every frame before handing it over).
      const net::JointsDecode d = net::decode_joints_key(c.pose(), type.bind_local, local);
      if (d == net::JointsDecode::kNoBaseline) return DecodeStatus::kNeedsBaseline;
      ok = d == net::JointsDecode::kOk;
      break;
    }
    default: return DecodeStatus::kNoJoints;
  }
  if (!ok) return DecodeStatus::kMalformed;
  for (const Transform& x : local)
    if (!finite(x)) return DecodeStatus::kNonFinite;
  return DecodeStatus::kOk;
}

DecodeStatus decode_vertices(const TypeInfo& type, const guff::v1::CharacterFrame& c, std::span<Vec3> vertices) {
  if (vertices.size() != type.num_vertices) return DecodeStatus::kBadBuffer;
  if (!known_format(static_cast<int>(c.format()))) return DecodeStatus::kUnknownFormat;
  // A type the server cannot skin gets an empty pose in the vertex formats.
  if (!is_vertex_format(c.format()) || (type.num_vertices == 0 && c.pose().empty())) return DecodeStatus::kNoVertices;
  const bool ok = c.format() == guff::v1::POSE_VERTICES_F32 ? net::decode_vertices_f32(c.pose(), vertices)
                                                            : net::decode_vertices_q16(c.pose(), vertices);
  if (!ok) return DecodeStatus::kMalformed;
  for (const Vec3& v : vertices)
    if (!finite(v)) return DecodeStatus::kNonFinite;
  return DecodeStatus::kOk;
}

bool local_to_model(std::span<const int> parents, std::span<const Transform> local, std::span<Transform> model) {
  const size_t n = local.size();
  if (model.size() != n || !parents_fit(parents, n)) return false;
  for (size_t j = 0; j < n; ++j) {
    const int p = parents[j];
    model[j] = p < 0 ? local[j] : compose(model[size_t(p)], local[j]);
  }
  return true;
}

bool model_to_local(std::span<const int> parents, std::span<const Transform> model, std::span<Transform> local) {
  const size_t n = model.size();
  if (local.size() != n || !parents_fit(parents, n)) return false;
  for (size_t j = n; j-- > 0;) {
    const int p = parents[j];
    local[j] = p < 0 ? model[j] : compose(inverse(model[size_t(p)]), model[j]);
  }
  return true;
}

bool skinning_palette(std::span<const Transform> model, std::span<const Transform> inverse_bind,
                      std::span<Mat3x4> palette) {
  if (inverse_bind.size() != model.size() || palette.size() != model.size()) return false;
  for (size_t j = 0; j < model.size(); ++j) palette[j] = to_mat3x4(compose(model[j], inverse_bind[j]));
  return true;
}

bool skinning_palette(std::span<const Transform> model, std::span<const Transform> inverse_bind,
                      std::span<Mat4> palette) {
  if (inverse_bind.size() != model.size() || palette.size() != model.size()) return false;
  for (size_t j = 0; j < model.size(); ++j) palette[j] = to_mat4(compose(model[j], inverse_bind[j]));
  return true;
}

// ---- PoseDecoder ---------------------------------------------------------------------------------
DecodeStatus PoseDecoder::decode(const TypeTable& types, const guff::v1::CharacterFrame& c) {
  const TypeInfo* type = types.at(c.type_index());
  if (type == nullptr) {
    type_ = nullptr;
    joints_ = vertices_ok_ = false;
    return DecodeStatus::kUnknownType;
  }
  return decode(*type, c);
}

DecodeStatus PoseDecoder::decode(const TypeInfo& type, const guff::v1::CharacterFrame& c) {
  type_ = &type;
  joints_ = vertices_ok_ = false;
  if (!known_format(static_cast<int>(c.format()))) return DecodeStatus::kUnknownFormat;
  if (is_joint_format(c.format())) {
    local_.resize(type.num_joints());
    model_.resize(type.num_joints());
    if (c.format() == guff::v1::POSE_MODEL_F32) {
      // Model space as sent (exact); local converted from it.
      if (!net::decode_joints_f32(c.pose(), model_)) return DecodeStatus::kMalformed;
      for (const Transform& x : model_)
        if (!finite(x)) return DecodeStatus::kNonFinite;
      model_to_local(type.parents, model_, local_);
    } else {
      const DecodeStatus s = decode_local(type, c, local_);
      if (s != DecodeStatus::kOk) return s;
      local_to_model(type.parents, local_, model_);
    }
    joints_ = true;
    return DecodeStatus::kOk;
  }
  if (is_vertex_format(c.format())) {
    vertices_.resize(type.num_vertices);
    const DecodeStatus s = decode_vertices(type, c, vertices_);
    vertices_ok_ = s == DecodeStatus::kOk;
    return s;
  }
  // POSE_STATE: the pose is sampled on the client (LocalSampler), not decoded.
  if (c.format() == guff::v1::POSE_STATE) return DecodeStatus::kNoJoints;
  // POSE_NONE: nothing to decode, but a non-empty payload is not what the format says.
  return c.pose().empty() ? DecodeStatus::kOk : DecodeStatus::kMalformed;
}

std::span<const Mat3x4> PoseDecoder::palette_3x4() {
  if (!joints_) return {};
  palette_3x4_.resize(model_.size());
  skinning_palette(model_, type_->inverse_bind, palette_3x4_);
  return palette_3x4_;
}

std::span<const Mat4> PoseDecoder::palette_4x4() {
  if (!joints_) return {};
  palette_4x4_.resize(model_.size());
  skinning_palette(model_, type_->inverse_bind, palette_4x4_);
  return palette_4x4_;
}

}  // namespace guff::client
