// Issue 14 item 5: keyframe vertices are skinned from exactly the joints reported for that
// keyframe, also when a stored quaternion has x^2 + y^2 + z^2 a hair above 1 (rounded exports).
// Every path (bind pose, baseframe, keyframes) takes its rotation from quat_from_md5; the reported
// joint is a unit quaternion that satisfies Doom's rule, and the vertices are its rotation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"

namespace guff {
namespace {

struct DQuat {
  double x, y, z, w;
};

// The file's (x, y, z) as the parser read them, in double; Doom's w (negative, Guff's convention)
// and the result divided by its length: the Hamilton rotation Doom's rule describes.
DQuat doom_rule(Vec3 stored) {
  const double x = stored.x, y = stored.y, z = stored.z;
  const double s = x * x + y * y + z * z;
  DQuat q{x, y, z, -std::sqrt(std::fabs(1.0 - s))};
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return DQuat{q.x / n, q.y / n, q.z / n, q.w / n};
}

// v rotated by the rotation of q: q v q^-1 with q^-1 = conj(q) / |q|^2 (a rotation for any q != 0).
Vec3 rotate_d(const DQuat& q, Vec3 vf) {
  const double vx = vf.x, vy = vf.y, vz = vf.z;
  const double n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
  // t = q v (v as a pure quaternion), then t conj(q) / n2.
  const double tw = -q.x * vx - q.y * vy - q.z * vz;
  const double tx = q.w * vx + q.y * vz - q.z * vy;
  const double ty = q.w * vy + q.z * vx - q.x * vz;
  const double tz = q.w * vz + q.x * vy - q.y * vx;
  const double rx = -tw * q.x + tx * q.w - ty * q.z + tz * q.y;
  const double ry = -tw * q.y + ty * q.w - tz * q.x + tx * q.z;
  const double rz = -tw * q.z + tz * q.w - tx * q.y + ty * q.x;
  return Vec3(static_cast<float>(rx / n2), static_cast<float>(ry / n2), static_cast<float>(rz / n2));
}

DQuat to_d(const Quat& q) { return DQuat{q.x, q.y, q.z, q.w}; }

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// A root at the origin and "hip" 40 units up whose stored orientation is (0.6, 0.6, z) with
// x^2 + y^2 + z^2 = 1 + excess, in the bind pose and in keyframe 0 (keyframe 1 is an ordinary
// rotation). Three vertices 50 units from the hip along its axes.
struct Case {
  std::string mesh, anim;
};
Case make_case(double excess) {
  const std::string z = num(std::sqrt(1.0 - 0.72 + excess));
  const std::string q = "( 0.6 0.6 " + z + " )";
  Case c;
  c.mesh =
      "MD5Version 10\ncommandline \"\"\nnumJoints 2\nnumMeshes 1\njoints {\n"
      "\"origin\" -1 ( 0 0 0 ) ( 0 0 0 )\n\"hip\" 0 ( 0 0 40 ) " +
      q +
      "\n}\nmesh {\nshader \"s\"\nnumverts 3\nvert 0 ( 0 0 ) 0 1\nvert 1 ( 0 0 ) 1 1\nvert 2 ( 0 0 ) 2 1\n"
      "numtris 1\ntri 0 0 1 2\nnumweights 3\nweight 0 1 1 ( 50 0 0 )\nweight 1 1 1 ( 0 50 0 )\n"
      "weight 2 1 1 ( 0 0 50 )\n}\n";
  c.anim =
      "MD5Version 10\ncommandline \"\"\nnumFrames 2\nnumJoints 2\nframeRate 24\nnumAnimatedComponents 3\n"
      "hierarchy {\n\"origin\" -1 0 0\n\"hip\" 0 56 0\n}\n"
      "bounds {\n( -100 -100 -100 ) ( 100 100 100 )\n( -100 -100 -100 ) ( 100 100 100 )\n}\n"
      "baseframe {\n( 0 0 0 ) ( 0 0 0 )\n( 0 0 40 ) ( 0 0 0 )\n}\n"
      "frame 0 {\n0.6 0.6 " +
      z + "\n}\nframe 1 {\n0.1 0.2 0.3\n}\n";
  return c;
}

// got equals want up to sign (q and -q are one rotation; composing with the root's (0, 0, 0, -1)
// flips it), is unit and satisfies Doom's rule.
void expect_same_rotation(Quat got, const DQuat& want, const char* what) {
  if (got.x * want.x + got.y * want.y + got.z * want.z + got.w * want.w < 0.0) got = -got;
  EXPECT_NEAR(got.x, want.x, 1e-6) << what;
  EXPECT_NEAR(got.y, want.y, 1e-6) << what;
  EXPECT_NEAR(got.z, want.z, 1e-6) << what;
  EXPECT_NEAR(got.w, want.w, 1e-6) << what;
  // Unit, and Doom's rule holds on the reported components: w^2 = |1 - x^2 - y^2 - z^2|.
  const DQuat g = to_d(got);
  EXPECT_NEAR(g.x * g.x + g.y * g.y + g.z * g.z + g.w * g.w, 1.0, 4e-7) << what;
  EXPECT_NEAR(g.w * g.w, std::fabs(1.0 - (g.x * g.x + g.y * g.y + g.z * g.z)), 4e-7) << what;
}

TEST(QuaternionW, KeyframeVerticesAreTheRotationOfTheReportedJoints) {
  for (const double excess : {0.0, 1e-7, 1e-5, 1e-3, 1e-2}) {
    SCOPED_TRACE("x^2 + y^2 + z^2 = 1 + " + num(excess));
    const Case c = make_case(excess);
    auto mesh = md5::parse_mesh(c.mesh, "w.md5mesh");
    ASSERT_TRUE(mesh) << mesh.error().to_string();
    auto anim = md5::parse_anim(c.anim, "w.md5anim");
    ASSERT_TRUE(anim) << anim.error().to_string();
    auto model = build_model(*mesh, "w.md5mesh");
    ASSERT_TRUE(model) << model.error().to_string();
    auto clip = Clip::build(*anim, *model->skeleton, "w", "w.md5anim");
    ASSERT_TRUE(clip) << clip.error().to_string();
    const Vec3 stored = mesh->joints[1].orientation;
    const DQuat rule = doom_rule(stored);

    // The bind pose and the keyframe both read the rotation by the rule.
    expect_same_rotation(model->skeleton->bind_model()[1].rotation, rule, "bind pose");
    expect_same_rotation((*clip)->keyframe(0)[1].rotation, rule, "keyframe 0");
    EXPECT_LE(model->skeleton->bind_model()[1].rotation.w, 0.0f);  // as read: w negative
    EXPECT_LE((*clip)->keyframe(0)[1].rotation.w, 0.0f);

    // Keyframe 0 through the jobs: the reported (model-space) joint and the vertices skinned from it.
    std::vector<Transform> local(2), pose(2);
    std::vector<JointMatrix> palette(2);
    std::vector<Vec3> positions(3);
    ASSERT_TRUE((SampleJob{clip->get(), 0.0f, local}.run()));
    ASSERT_TRUE((LocalToModelJob{model->skeleton.get(), local, pose}.run()));
    ASSERT_TRUE((SkinJob{model->mesh.get(), pose, palette, positions, {}}.run()));
    const Transform& hip = pose[1];
    expect_same_rotation(hip.rotation, rule, "reported joint");
    const Vec3 offsets[3] = {Vec3(50, 0, 0), Vec3(0, 50, 0), Vec3(0, 0, 50)};
    for (int v = 0; v < 3; ++v) {
      // From the reported joint, read as any consumer reads a quaternion (q v q^-1) ...
      const Vec3 from_report = hip.translation + rotate_d(to_d(hip.rotation), offsets[v]);
      // ... and from the file by Doom's rule.
      const Vec3 from_file = Vec3(0, 0, 40) + rotate_d(rule, offsets[v]);
      EXPECT_NEAR(glm::length(positions[size_t(v)] - from_report), 0.0f, 1e-4f) << "vertex " << v;
      EXPECT_NEAR(glm::length(positions[size_t(v)] - from_file), 0.0f, 1e-4f) << "vertex " << v;
      // A rotation keeps the distance to the joint.
      EXPECT_NEAR(glm::length(positions[size_t(v)] - hip.translation), 50.0f, 1e-4f) << "vertex " << v;
    }
  }
}

TEST(QuaternionW, QuatFromMd5IsUnitAndKeepsXyzWhenTheSumIsAtMostOne) {
  // At most 1: x y z are kept bit for bit (so md5_from_quat round-trips the file), w from double.
  const Vec3 in(0.1f, 0.2f, 0.3f);
  const Quat q = quat_from_md5(in);
  EXPECT_EQ(q.x, in.x);
  EXPECT_EQ(q.y, in.y);
  EXPECT_EQ(q.z, in.z);
  EXPECT_EQ(md5_from_quat(q), in);
  const double s = double(in.x) * in.x + double(in.y) * in.y + double(in.z) * in.z;
  EXPECT_EQ(q.w, static_cast<float>(-std::sqrt(1.0 - s)));
  // Exactly 1: w = 0 (a half turn).
  EXPECT_EQ(quat_from_md5(Vec3(0.0f, 0.0f, -1.0f)).w, 0.0f);
  // Above 1: unit, same direction as (x, y, z).
  const Quat over = quat_from_md5(Vec3(0.8f, 0.6f, 0.1f));  // sum 1.01
  const double n2 =
      double(over.x) * over.x + double(over.y) * over.y + double(over.z) * over.z + double(over.w) * over.w;
  EXPECT_NEAR(n2, 1.0, 2e-7);
  EXPECT_NEAR(over.x / over.y, 0.8f / 0.6f, 1e-6f);
  EXPECT_NEAR(over.w, -std::sqrt(0.01 / 1.02), 1e-6);
}

}  // namespace
}  // namespace guff
