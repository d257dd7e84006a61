// Runtime data built from the real files in ../shared/data/md5: bind poses and animated poses
// checked against what the files themselves say.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/md5/md5.h"
#include "guff/rig/bounds_check.h"
#include "guff/rig/model.h"
#include "support/test_support.h"

namespace guff {
namespace {

std::string data(const std::string& name) { return test::md5_data_dir() + "/" + name; }

TEST(RigRealAssets, SimpleCubeBindPoseHasItsCornersAtPlusMinus32) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(data("SimpleCube.md5mesh"));
  ASSERT_TRUE(model) << model.error().to_string();
  ASSERT_EQ(model->mesh->num_vertices(), 24);
  for (const Vec3& p : model->mesh->bind_positions())
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(std::fabs(p[c]), 32.0f, 1e-4f) << p.x << " " << p.y << " " << p.z;
  EXPECT_NEAR(model->mesh->bind_bounds().min.x, -32.0f, 1e-4f);
  EXPECT_NEAR(model->mesh->bind_bounds().max.z, 32.0f, 1e-4f);
}

TEST(RigRealAssets, SimpleCubeNormalsPointOutwards) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(data("SimpleCube.md5mesh"));
  ASSERT_TRUE(model);
  const Mesh& m = *model->mesh;
  std::vector<JointMatrix> palette(size_t(model->skeleton->num_joints()));
  std::vector<Vec3> positions(size_t(m.num_vertices())), normals(positions.size());
  SkinJob job;
  job.mesh = &m;
  job.model = model->skeleton->bind_model();
  job.palette = palette;
  job.positions = positions;
  job.normals = normals;
  ASSERT_TRUE(job.run());
  // Clockwise-front winding (Doom): every vertex normal points away from the cube's centre.
  for (size_t v = 0; v < positions.size(); ++v) EXPECT_GT(glm::dot(normals[v], positions[v]), 0.0f) << v;
}

TEST(RigRealAssets, BobSkeletonKeepsTheFileBindPose) {
  GUFF_REQUIRE_MD5_DATA();
  auto file = md5::load_mesh(data("Bob.md5mesh"));
  ASSERT_TRUE(file) << file.error().to_string();
  auto model = build_model(*file, "Bob.md5mesh");
  ASSERT_TRUE(model) << model.error().to_string();
  const Skeleton& s = *model->skeleton;
  ASSERT_EQ(s.num_joints(), 33);
  EXPECT_EQ(s.names()[7], "head");
  EXPECT_EQ(s.parents()[7], s.find("neck"));
  // local -> model of the parent-relative bind pose gives the file's model-space joints back.
  std::vector<Transform> model_pose(33);
  LocalToModelJob l2m;
  l2m.skeleton = &s;
  l2m.local = s.bind_local();
  l2m.model = model_pose;
  ASSERT_TRUE(l2m.run());
  // Six of Bob's joints store x^2 + y^2 + z^2 slightly above 1, so Doom's w gives a quaternion a
  // little longer than 1; Doom does not renormalise and neither do we, which moves joints by up to
  // ~2e-4 units through the chain.
  for (size_t j = 0; j < 33; ++j) {
    EXPECT_NEAR(glm::length(model_pose[j].translation - file->joints[j].position), 0.0f, 5e-4f) << s.names()[j];
    EXPECT_LT(rotation_angle_between(model_pose[j].rotation, quat_from_md5(file->joints[j].orientation)), 1e-4f);
  }
  // 875 vertices in 6 sections; Bob stands on the floor (z from ~0 to ~67) facing +-Y with arms out.
  EXPECT_EQ(model->mesh->num_vertices(), 875);
  EXPECT_EQ(model->mesh->sections().size(), 6u);
  const Aabb& b = model->mesh->bind_bounds();
  EXPECT_NEAR(b.min.z, 0.0f, 0.5f);
  EXPECT_NEAR(b.max.z, 67.1f, 0.5f);
}

TEST(RigRealAssets, BobKeyframesMatchTheFileBoundsInXAndZ) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(data("Bob.md5mesh"));
  ASSERT_TRUE(model);
  auto clip = load_clip(data("Bob.md5anim"), *model->skeleton);
  ASSERT_TRUE(clip) << clip.error().to_string();
  const size_t nj = 33;
  std::vector<Transform> local(nj), pose(nj);
  std::vector<JointMatrix> palette(nj);
  std::vector<Vec3> positions(size_t(model->mesh->num_vertices()));
  for (int f = 0; f < (*clip)->num_frames(); f += 7) {
    ASSERT_TRUE((SampleJob{clip->get(), static_cast<float>(f), local}.run()));
    LocalToModelJob l2m;
    l2m.skeleton = model->skeleton.get();
    l2m.local = local;
    l2m.model = pose;
    ASSERT_TRUE(l2m.run());
    SkinJob skin;
    skin.mesh = model->mesh.get();
    skin.model = pose;
    skin.palette = palette;
    skin.positions = positions;
    ASSERT_TRUE(skin.run());
    Aabb skinned;
    for (const Vec3& p : positions) skinned.add(p);
    const Aabb& file_bounds = (*clip)->frame_bounds(f);
    // The exporter's box matches the skinned mesh of that frame in X and Z (within rounding). Its Y
    // range is not the mesh's: Bob's Blender exporter wrote y up to ~73 where the mesh reaches ~11,
    // and a y minimum up to 0.7 units inside the mesh, so Y is not asserted.
    for (int c : {0, 2}) {
      EXPECT_NEAR(skinned.min[c], file_bounds.min[c], 0.05f) << "frame " << f << " axis " << c;
      EXPECT_NEAR(skinned.max[c], file_bounds.max[c], 0.05f) << "frame " << f << " axis " << c;
    }
  }
}

// Issue 14 item 3 on a real export: Bob's boxes miss its mesh in Y (see above), by more than the
// tolerance on a few keyframes: a warning at the worst keyframe's bounds line; real files with
// boxes that hold the mesh give none (the multi-root rig in tests/rig/multi_root_test.cpp).
TEST(RigRealAssets, BobsBoxesMissItsMeshInYAndThatIsAWarning) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(data("Bob.md5mesh"));
  ASSERT_TRUE(model);
  auto anim = md5::load_anim(data("Bob.md5anim"));
  ASSERT_TRUE(anim) << anim.error().to_string();
  auto clip = Clip::build(*anim, *model->skeleton, "bob", "Bob.md5anim");
  ASSERT_TRUE(clip) << clip.error().to_string();
  const KeyframeBoundsCheck c = check_keyframe_bounds(*model, **clip);
  const Vec3 size = model->mesh->bind_bounds().size();
  EXPECT_FLOAT_EQ(c.tolerance, 0.01f + 0.01f * std::max({size.x, size.y, size.z}));
  EXPECT_EQ(c.frames_outside, 6);
  EXPECT_EQ(c.worst_frame, 109);
  EXPECT_NEAR(c.worst_distance, 1.145f, 0.01f);
  // Out in Y only: X and Z are within the tolerance at every keyframe (the test above: 0.05).
  const Aabb& box = (*clip)->frame_bounds(c.worst_frame);
  EXPECT_NEAR(box.min.y - c.worst_position.y, c.worst_distance, 1e-4f);
  const auto w = keyframe_bounds_warnings(*model, **clip, *anim, "Bob.md5anim");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].line, 155);  // frame 109's line of the bounds block (which starts at line 45)
  EXPECT_EQ(w[0].column, 2);
  EXPECT_NE(w[0].message.find("6 of 140 keyframes"), std::string::npos) << w[0].message;
}

}  // namespace
}  // namespace guff
