#pragma once
// A small rig with three roots (issue 14 item 1), as md5mesh / md5anim text written for the tests,
// and the poses and vertices worked out by hand. Sauerbraten's player model is shaped like this:
// joint 0 carries the body, later joints with parent -1 carry props and tags.
//
//   0 origin  -1   the motion root (re-based, root motion)
//   1 body     0
//   2 arm      1   bind: turned +90 degrees about Z
//   3 prop    -1   a second root: not re-based, carries no root motion
//   4 tip      3
//   5 tag     -1   a third root without vertices
//
// Vertices (one mesh block): v0 on body, v1 on arm, v2 on tip, v3 half arm / half prop (a vertex
// weighted across two roots). The anim's 3 keyframes move origin along +X (baseframe x = 5, so
// re-based x = 0, 2, 4; its unanimated z = 3 becomes 0 as Doom re-bases), turn arm and prop about
// Z (0, then +90, +180 degrees for prop; +90, 0, +180 for arm) and slide prop along +Y (4, 6, 8).
// tag stays at its baseframe (0, -8, 2). The file's bounds hold the re-based pose exactly.

#include <array>
#include <string>

#include "guff/base/math.h"

namespace guff::test::multi_root {

inline constexpr int kJoints = 6;
inline constexpr int kVertices = 4;
inline constexpr int kFrames = 3;

inline const std::string kMesh =
    "MD5Version 10\n"                                // 1
    "commandline \"multi-root test rig\"\n"          // 2
    "numJoints 6\n"                                  // 3
    "numMeshes 1\n"                                  // 4
    "joints {\n"                                     // 5
    "\t\"origin\" -1 ( 0 0 0 ) ( 0 0 0 )\n"          // 6
    "\t\"body\" 0 ( 0 0 10 ) ( 0 0 0 )\n"            // 7
    "\t\"arm\" 1 ( 0 0 20 ) ( 0 0 -0.707106781 )\n"  // 8
    "\t\"prop\" -1 ( 30 0 0 ) ( 0 0 0 )\n"           // 9
    "\t\"tip\" 3 ( 30 0 5 ) ( 0 0 0 )\n"             // 10
    "\t\"tag\" -1 ( 0 -8 0 ) ( 0 0 0 )\n"            // 11
    "}\n"                                            // 12
    "mesh {\n"                                       // 13
    "\tshader \"twin\"\n"                            // 14
    "\tnumverts 4\n"                                 // 15
    "\tvert 0 ( 0 0 ) 0 1\n"                         // 16
    "\tvert 1 ( 1 0 ) 1 1\n"                         // 17
    "\tvert 2 ( 0 1 ) 2 1\n"                         // 18
    "\tvert 3 ( 1 1 ) 3 2\n"                         // 19
    "\tnumtris 2\n"                                  // 20
    "\ttri 0 0 1 2\n"                                // 21
    "\ttri 1 0 2 3\n"                                // 22
    "\tnumweights 5\n"                               // 23
    "\tweight 0 1 1 ( 1 0 0 )\n"                     // 24
    "\tweight 1 2 1 ( 2 0 0 )\n"                     // 25
    "\tweight 2 4 1 ( 0 1 0 )\n"                     // 26
    "\tweight 3 2 0.5 ( 0 0 1 )\n"                   // 27
    "\tweight 4 3 0.5 ( 0 0 -1 )\n"                  // 28
    "}\n";                                           // 29

inline const std::string kAnim =
    "MD5Version 10\n"                        // 1
    "commandline \"multi-root test rig\"\n"  // 2
    "numFrames 3\n"                          // 3
    "numJoints 6\n"                          // 4
    "frameRate 24\n"                         // 5
    "numAnimatedComponents 4\n"              // 6
    "hierarchy {\n"                          // 7
    "\t\"origin\" -1 1 0\n"                  // 8   Tx
    "\t\"body\" 0 0 0\n"                     // 9
    "\t\"arm\" 1 32 1\n"                     // 10  Qz
    "\t\"prop\" -1 34 2\n"                   // 11  Ty Qz
    "\t\"tip\" 3 0 0\n"                      // 12
    "\t\"tag\" -1 0 0\n"                     // 13
    "}\n"                                    // 14
    "bounds {\n"                             // 15
    "\t( 0 0 5 ) ( 30 5 20 )\n"              // 16
    "\t( 3 0 5 ) ( 29 6 20 )\n"              // 17
    "\t( 2 0 5 ) ( 30 7 20 )\n"              // 18
    "}\n"                                    // 19
    "baseframe {\n"                          // 20
    "\t( 5 0 3 ) ( 0 0 0 )\n"                // 21
    "\t( 0 0 10 ) ( 0 0 0 )\n"               // 22
    "\t( 0 0 10 ) ( 0 0 -0.707106781 )\n"    // 23
    "\t( 30 4 0 ) ( 0 0 0 )\n"               // 24
    "\t( 0 0 5 ) ( 0 0 0 )\n"                // 25
    "\t( 0 -8 2 ) ( 0 0 0 )\n"               // 26
    "}\n"                                    // 27
    "frame 0 {\n\t5 -0.707106781 4 0\n}\n"   // 28-30
    "frame 1 {\n\t7 0 6 -0.707106781\n}\n"   // 31-33
    "frame 2 {\n\t9 -1 8 -1\n}\n";           // 34-36

inline constexpr std::array<int, kJoints> kParents = {-1, 0, 1, -1, 3, -1};

// Model-space joint positions and rotation angles about Z (degrees) per keyframe, by hand.
inline const std::array<std::array<Vec3, kJoints>, kFrames> kJointPositions = {{
    {Vec3(0, 0, 0), Vec3(0, 0, 10), Vec3(0, 0, 20), Vec3(30, 4, 0), Vec3(30, 4, 5), Vec3(0, -8, 2)},
    {Vec3(2, 0, 0), Vec3(2, 0, 10), Vec3(2, 0, 20), Vec3(30, 6, 0), Vec3(30, 6, 5), Vec3(0, -8, 2)},
    {Vec3(4, 0, 0), Vec3(4, 0, 10), Vec3(4, 0, 20), Vec3(30, 8, 0), Vec3(30, 8, 5), Vec3(0, -8, 2)},
}};
inline const std::array<std::array<float, kJoints>, kFrames> kJointDegreesAboutZ = {{
    {0, 0, 90, 0, 0, 0},
    {0, 0, 0, 90, 90, 0},
    {0, 0, 180, 180, 180, 0},
}};
inline const std::array<std::array<Vec3, kVertices>, kFrames> kVertexPositions = {{
    {Vec3(1, 0, 10), Vec3(0, 2, 20), Vec3(30, 5, 5), Vec3(15, 2, 10)},
    {Vec3(3, 0, 10), Vec3(4, 0, 20), Vec3(29, 6, 5), Vec3(16, 3, 10)},
    {Vec3(5, 0, 10), Vec3(2, 0, 20), Vec3(30, 7, 5), Vec3(17, 4, 10)},
}};
// Bind pose (the md5mesh joints): v0..v3.
inline const std::array<Vec3, kVertices> kBindVertices = {Vec3(1, 0, 10), Vec3(0, 2, 20), Vec3(30, 1, 5),
                                                          Vec3(15, 0, 10)};
// Joint 0's re-based translation per keyframe (the clip's root motion).
inline const std::array<Vec3, kFrames> kRootTranslation = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(4, 0, 0)};

}  // namespace guff::test::multi_root
