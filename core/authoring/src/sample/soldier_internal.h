#pragma once
// Internals of the built-in soldier (guff/sample/soldier.h), shared by its translation units:
// soldier_rig.cpp (deterministic math + skeleton), soldier_mesh.cpp (geometry and skin weights),
// soldier_clips.cpp (animation clips) and soldier.cpp (assembly and writing).

#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/md5/md5.h"
#include "guff/sample/soldier.h"

namespace guff::sample::detail {

// ---- deterministic math ------------------------------------------------------------------------
// libm's sin/cos/exp/pow may differ in the last bit between C libraries and versions; the soldier
// must be the same bytes everywhere, so it only uses + - * / and sqrt (all correctly rounded by
// IEEE 754) through these.
double det_sin(double x);
double det_cos(double x);
double det_exp(double x);
float radians(float degrees);
// Rotation by `degrees` about the unit `axis` (right-hand rule).
Quat axis_angle(const Vec3& axis, float degrees);
// Normalised linear interpolation along the shortest path (enough for the small blends here).
Quat nlerp(const Quat& a, const Quat& b, float t);
float smoothstep(float edge0, float edge1, float x);

// ---- skeleton ----------------------------------------------------------------------------------
struct RigJoint {
  std::string name;
  int parent = -1;
  Vec3 tip{0.0f};                 // end of the bone in the bind pose (a child joint or a chosen point), model space
  Vec3 stored_orientation{0.0f};  // what the md5mesh stores
  Transform bind;                 // bind pose in model space exactly as a reader reconstructs it from the file
  Transform local;                // bind pose relative to the parent (the anims' rest pose)
};

struct Rig {
  std::vector<RigJoint> joints;
  // Index of the joint called `name`; the name must exist (the soldier's own tables use it).
  int at(std::string_view name) const;
};

Rig build_rig();

// ---- mesh --------------------------------------------------------------------------------------
struct BuiltMesh {
  md5::MeshFile file;
  std::vector<std::vector<Vec3>> positions;  // per section: the bind positions the generator made
};

BuiltMesh build_mesh(const Rig& rig);

// ---- clips -------------------------------------------------------------------------------------
std::vector<SampleClip> build_clips(const Rig& rig, const md5::MeshFile& mesh);

// Model-space joint transforms of frame f as a reader computes them (baseframe + flagged
// components, w recovered with quat_from_md5, r = rp*rc, t = tp + rp*tc).
void frame_model_space(const md5::AnimFile& anim, int f, std::vector<Transform>& out);

// Bounds of the mesh skinned with Doom's formula at the given model-space joints.
Aabb skinned_bounds(const md5::MeshFile& mesh, const std::vector<Transform>& model);

}  // namespace guff::sample::detail
