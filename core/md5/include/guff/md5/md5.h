#pragma once
// MD5 version 10 files as raw, mutable structs: exactly what the file says, nothing derived.
// The parsers follow ../shared/reference/md5-format.md (Doom 3's reading); docs/md5.md lists
// where Guff is stricter than Doom (every index and count is checked).
//
// Runtime data (guff::Skeleton, guff::Mesh, guff::Clip in guff/rig) is built from these.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"

namespace guff::md5 {

// Where a token starts in the text: 1-based line and column (bytes), as in Error. 0 = not known
// (a struct built in code rather than parsed).
struct SourcePos {
  int line = 0;
  int column = 0;
};

// ---- md5mesh ---------------------------------------------------------------------------------

struct MeshJoint {
  std::string name;
  int parent = -1;         // -1: a root (joint 0 always is; others may be). Else parent < own index.
  Vec3 position{0.0f};     // bind pose, MODEL space
  Vec3 orientation{0.0f};  // x y z as stored; the rotation is quat_from_md5(orientation)
};

struct MeshVertex {
  Vec2 uv{0.0f};         // (s, t), t grows downwards as in the file
  int weight_start = 0;  // first weight of this vertex in MeshPart::weights
  int weight_count = 0;  // >= 1; weight_start + weight_count <= weights.size()
};

struct MeshWeight {
  int joint = 0;        // 0 <= joint < joints.size()
  float bias = 0.0f;    // raw, not normalised (Doom does not normalise)
  Vec3 position{0.0f};  // offset in the joint's bind-pose frame
};

struct MeshPart {
  std::string name;  // the optional "name" line; empty when absent
  std::string shader;
  std::vector<MeshVertex> vertices;
  std::vector<std::array<int, 3>> triangles;  // vertex indices, as in the file (clockwise front)
  std::vector<MeshWeight> weights;
};

struct MeshFile {
  std::string commandline;
  std::vector<MeshJoint> joints;
  std::vector<MeshPart> meshes;  // the numMeshes blocks Doom reads
  // What the parser accepted but a person should know, in file order: a `mesh` block after the
  // last of numMeshes (Doom ignores it and everything after it; so does Guff). Each names the file,
  // line and column like an Error.
  std::vector<Warning> warnings;
};

// ---- md5anim ---------------------------------------------------------------------------------

// The component flag bits, in the order their values appear in a frame.
enum ComponentBit : int { kTx = 1, kTy = 2, kTz = 4, kQx = 8, kQy = 16, kQz = 32 };

struct AnimJoint {
  std::string name;
  int parent = -1;  // -1: a root (joint 0 always is; others may be). Else 0 <= parent < own index.
  int flags = 0;    // 0..63, ComponentBit
  int start = 0;    // first component in each frame; start + popcount(flags) <= components
};

// Where a hierarchy line's name and parent index are (AnimFile::hierarchy_at).
struct AnimJointPos {
  SourcePos name;
  SourcePos parent;
};

struct BaseJoint {
  Vec3 position{0.0f};     // parent-relative
  Vec3 orientation{0.0f};  // x y z as stored
};

struct AnimFile {
  std::string commandline;
  int frame_rate = 24;              // > 0
  int num_frames = 0;               // > 0
  int num_animated_components = 0;  // 0 <= n <= 6 * joints
  std::vector<AnimJoint> hierarchy;
  std::vector<Aabb> bounds;          // one per frame, model space
  std::vector<BaseJoint> baseframe;  // one per joint
  std::vector<float> components;     // num_frames * num_animated_components, frame-major
  // Where things are in the text, for mesh/anim mismatch errors (Clip::build). Empty / {} for an
  // AnimFile made in code; the parser fills one hierarchy_at entry per joint.
  SourcePos num_joints_at;                 // the numJoints count
  std::vector<AnimJointPos> hierarchy_at;  // per joint: its hierarchy line
  std::vector<SourcePos> bounds_line_at;   // per frame: its bounds line (for bounds warnings)

  const float* frame(int f) const { return components.data() + size_t(f) * num_animated_components; }
};

// ---- parsing ---------------------------------------------------------------------------------
// `text` is the whole file; `file_name` is only used in error messages. Parsing never reads
// outside `text`, never allocates more than the text could describe, and reports the first
// problem as "file:line:col: expected ...".

Result<MeshFile> parse_mesh(std::string_view text, std::string_view file_name);
Result<AnimFile> parse_anim(std::string_view text, std::string_view file_name);

// Reads the file and parses it. A file that cannot be read is an Error with line 0.
Result<MeshFile> load_mesh(const std::string& path);
Result<AnimFile> load_anim(const std::string& path);

// Mesh/anim compatibility as Doom checks it (joint count, names in order, parents).
// Returns an empty message when they match. (Clip::build makes the same checks against a
// Skeleton and returns them as Errors at the anim's positions.)
std::string check_compatible(const MeshFile& mesh, const AnimFile& anim);

// ---- writing ---------------------------------------------------------------------------------
// Text Doom 3 and our parser read back exactly (floats with enough digits to round-trip).
std::string write_mesh(const MeshFile& mesh);
std::string write_anim(const AnimFile& anim);

}  // namespace guff::md5
