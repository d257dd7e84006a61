#pragma once
// guff::client pose decoding: from one CharacterFrame and its type (types.h) to what renderers use —
// parent-relative (local) and model-space joint transforms, a skinning palette, skinned vertices.
// The byte formats are docs/wire-format.md's; the decoders underneath are guff::net's
// (guff/wire/pose_codec.h), checked against the golden vectors. docs/sdk.md "Decoding and
// interpolation".
//
// Contract:
// * Nothing here reads outside the payload: a malformed pose (wrong size or count, a bad header,
//   truncated, trailing bytes), an out-of-range type_index or a format that does not carry what was
//   asked for returns a DecodeStatus other than kOk and leaves the output unspecified. The SDK also
//   rejects a decoded pose holding a NaN or an infinity (guff never sends one).
// * The free functions write into caller spans and never allocate. PoseDecoder owns its buffers and
//   reuses them: once it has decoded the largest type it meets, decode() allocates nothing.
// * Not synchronised: one PoseDecoder per thread (a TypeTable may be shared).
//
// Spaces: `local` is parent-relative (joint j relative to parents[j]; a root relative to the model
// origin), `model` is model space (model[j] = model[parents[j]] * local[j]). Neither includes the
// character's world transform (CharacterFrame.position + heading, world_transform()); root motion
// is in the position, not in the joints.
//
// Skinning palette: palette[j] = model[j] * inverse_bind[j], so a bind-pose vertex v skinned by
// joints j with weights w_j is sum_j w_j * palette[j] * v (linear blend skinning, model space).
// Mat3x4 is row-major 3 rows of 4 floats, Mat4 column-major (OpenGL order); types.h says exactly.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/client/types.h"
#include "guff/v1/guff.pb.h"

namespace guff::client {

enum class DecodeStatus : uint8_t {
  kOk = 0,
  kUnknownType,    // type_index is not in the TypeTable
  kNoJoints,       // the format carries no joints (POSE_NONE or a vertex format) but joints were asked for
  kNoVertices,     // the format carries no vertices (POSE_NONE, joint formats), or the type has no mesh
  kMalformed,      // the payload does not have the format's layout for the type's joint / vertex count
  kNonFinite,      // decoded, but a value is NaN or infinite
  kUnknownFormat,  // a PoseFormat value this SDK does not know
  kBadBuffer,      // the caller's span does not hold exactly the type's joint / vertex count
  kNeedsBaseline,  // a POSE_JOINTS_QUANTIZED_DELTA delta record: resolve the frame first (guff/client/delta.h)
};
const char* to_string(DecodeStatus status);

inline bool is_joint_format(guff::v1::PoseFormat f) {
  return f == guff::v1::POSE_LOCAL_F32 || f == guff::v1::POSE_MODEL_F32 || f == guff::v1::POSE_JOINTS_QUANTIZED ||
         f == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
}
inline bool is_vertex_format(guff::v1::PoseFormat f) {
  return f == guff::v1::POSE_VERTICES_F32 || f == guff::v1::POSE_VERTICES_Q16;
}

// The character's model space -> world space transform: position, then heading about +Z.
Transform world_transform(const guff::v1::CharacterFrame& c);

// Parent-relative joints from any joint format: POSE_LOCAL_F32 as sent, POSE_JOINTS_QUANTIZED (and
// POSE_JOINTS_QUANTIZED_DELTA keys) with the type's bind_local for the translations it does not send, POSE_MODEL_F32
// converted with model_to_local. `local` must hold type.num_joints().
DecodeStatus decode_local(const TypeInfo& type, const guff::v1::CharacterFrame& c, std::span<Transform> local);
// Model-space vertices from a vertex format (POSE_VERTICES_F32 exact, POSE_VERTICES_Q16 within
// guff::net::vertex_q16_error_bound). `vertices` must hold type.num_vertices. A type the server
// cannot skin (num_vertices 0) arrives with an empty pose: kNoVertices.
DecodeStatus decode_vertices(const TypeInfo& type, const guff::v1::CharacterFrame& c, std::span<Vec3> vertices);

// model[j] = model[parents[j]] * local[j] (a root: local[j]). False (nothing written) when the
// sizes differ or a parent does not precede its joint. `model` must not alias `local`.
bool local_to_model(std::span<const int> parents, std::span<const Transform> local, std::span<Transform> model);
// The inverse: local[j] = inverse(model[parents[j]]) * model[j]. `local` may alias `model` (the
// joints are converted last to first, so every parent is still in model space when its child is).
bool model_to_local(std::span<const int> parents, std::span<const Transform> model, std::span<Transform> local);
// palette[j] = model[j] * inverse_bind[j]. False when the sizes differ.
bool skinning_palette(std::span<const Transform> model, std::span<const Transform> inverse_bind,
                      std::span<Mat3x4> palette);
bool skinning_palette(std::span<const Transform> model, std::span<const Transform> inverse_bind,
                      std::span<Mat4> palette);

// Decodes frames with buffers of its own (reused; see the contract above).
class PoseDecoder {
 public:
  // Decodes one character of a frame: a joint format fills local() and model() (POSE_MODEL_F32's
  // model() is the payload's bits, its local() converted; the other joint formats the other way
  // round), a vertex format vertices(), POSE_NONE nothing (kOk, has_joints() and has_vertices()
  // false). POSE_STATE carries no pose to decode (kNoJoints): sample it with a LocalSampler
  // (guff/client/sample_locally.h). On an error every span is empty.
  DecodeStatus decode(const TypeTable& types, const guff::v1::CharacterFrame& c);
  DecodeStatus decode(const TypeInfo& type, const guff::v1::CharacterFrame& c);

  const TypeInfo* type() const { return type_; }  // the last decode's type (null after kUnknownType)
  bool has_joints() const { return joints_; }
  bool has_vertices() const { return vertices_ok_; }
  std::span<const Transform> local() const {
    return joints_ ? std::span<const Transform>(local_) : std::span<const Transform>();
  }
  std::span<const Transform> model() const {
    return joints_ ? std::span<const Transform>(model_) : std::span<const Transform>();
  }
  std::span<const Vec3> vertices() const {
    return vertices_ok_ ? std::span<const Vec3>(vertices_) : std::span<const Vec3>();
  }
  // The skinning palette of the decoded joints (computed on each call; empty without joints).
  std::span<const Mat3x4> palette_3x4();
  std::span<const Mat4> palette_4x4();

 private:
  const TypeInfo* type_ = nullptr;
  bool joints_ = false;
  bool vertices_ok_ = false;
  std::vector<Transform> local_, model_;
  std::vector<Vec3> vertices_;
  std::vector<Mat3x4> palette_3x4_;
  std::vector<Mat4> palette_4x4_;
};

}  // namespace guff::client
