#pragma once
// Small MD5 data made in code for unit tests of rig and jobs (independent of the parser).

#include "guff/md5/md5.h"

namespace guff::test {

// A chain of `joints` joints along +X, 10 units apart, each turned a little about Z; a box mesh
// (8 corners, 12 clockwise-front triangles, 2 weights per vertex on neighbouring joints).
md5::MeshFile make_chain_mesh(int joints = 4);
// An animation for make_chain_mesh: every joint rotates about Z and the root translates
// along +X by `root_step` units per frame; all components animated (flags 63).
md5::AnimFile make_chain_anim(int joints = 4, int frames = 5, float root_step = 2.0f);

Quat axis_angle(Vec3 axis, float radians);

}  // namespace guff::test
