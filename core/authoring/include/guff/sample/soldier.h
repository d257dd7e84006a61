#pragma once
// The built-in sample character: a procedurally built humanoid soldier with a rifle, so that Guff
// runs, demos and tests without external assets.
//
// Contract:
// * MD5 model space (right-handed, Z up, X forward = facing), ~72 units tall standing on z = 0.
// * ~80 joints, joint 0 "origin" at the floor is the only root, parents precede children.
// * Mesh sections "body", "head", "helmet", "gear", "rifle" (shaders models/guff/soldier/<name>);
//   every vertex has 1..4 weights whose biases sum to 1 (within float rounding); triangles are
//   clockwise-front as Doom expects.
// * Clips at 24 fps: idle, walk, run (looping: last frame == first frame, except that the root
//   translation of walk/run advances along +X at ~60 and ~180 units/s), attack, pain, death,
//   alert, patrol_turn (play once). Baseframe = frame 0; only components that move are flagged.
// * Deterministic: the generator uses its own trigonometry (no libm transcendental calls), so the
//   same bytes come out on every call and every IEEE-754 machine.

#include <string>
#include <vector>

#include "guff/base/result.h"
#include "guff/md5/md5.h"

namespace guff::sample {

struct SampleClip {
  std::string name;  // also the file stem: <name>.md5anim
  md5::AnimFile anim;
  bool cycles = false;  // true for looping clips (idle, walk, run)
};

struct SampleCharacter {
  md5::MeshFile mesh;
  std::vector<SampleClip> clips;
  // Per mesh section, the model-space vertex positions the generator built; skinning the mesh at
  // its bind pose reproduces them (to float rounding). For tests and tools.
  std::vector<std::vector<Vec3>> bind_positions;
};

// Builds the soldier and all its clips.
SampleCharacter make_soldier();

// Writes soldier.md5mesh and one <clip>.md5anim per clip into dir (created if missing). Returns the
// written paths in order (mesh first), or an Error naming the file that could not be written.
Result<std::vector<std::string>> write_soldier(const std::string& dir);

}  // namespace guff::sample
