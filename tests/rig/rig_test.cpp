#include <gtest/gtest.h>

#include "guff/rig/model.h"
#include "support/synthetic.h"

namespace guff {
namespace {

using test::make_chain_anim;
using test::make_chain_mesh;

TEST(RigSkeleton, BuildsLocalBindPoseFromModelSpace) {
  const auto file = make_chain_mesh(4);
  auto s = Skeleton::build(file, "chain");
  ASSERT_TRUE(s) << s.error().to_string();
  const Skeleton& sk = **s;
  ASSERT_EQ(sk.num_joints(), 4);
  EXPECT_EQ(sk.parents()[0], -1);
  EXPECT_EQ(sk.parents()[3], 2);
  EXPECT_EQ(sk.find("j2"), 2);
  EXPECT_EQ(sk.find("J2"), -1);
  for (int j = 1; j < 4; ++j) {
    // Joint j sits 10 units along its parent's X axis, turned 0.1 j rad about Z.
    const Transform& l = sk.bind_local()[size_t(j)];
    EXPECT_NEAR(glm::length(l.translation - Vec3(10, 0, 0)), 0.0f, 1e-4f) << j;
    EXPECT_NEAR(rotation_angle_between(l.rotation, test::axis_angle(Vec3(0, 0, 1), 0.1f * float(j))), 0.0f, 1e-5f);
    const Transform back = compose(sk.bind_model()[size_t(sk.parents()[size_t(j)])], l);
    EXPECT_NEAR(glm::length(back.translation - sk.bind_model()[size_t(j)].translation), 0.0f, 1e-4f);
  }
}

TEST(RigSkeleton, BreadthFirstOrderVisitsEveryJointOnceParentsFirst) {
  // A tree: 0 -> 1 -> 2 -> 3 and 0 -> 4 -> 5 (file order depth-first).
  auto file = make_chain_mesh(6);
  file.joints[4].parent = 0;
  file.joints[4].position = file.joints[1].position;
  file.joints[5].parent = 4;
  auto s = Skeleton::build(file);
  ASSERT_TRUE(s) << s.error().to_string();
  const auto order = (*s)->breadth_first_order();
  EXPECT_EQ(std::vector<int>(order.begin(), order.end()), (std::vector<int>{0, 1, 4, 2, 5, 3}));
}

TEST(RigSkeleton, RejectsNoJointsAndChildBeforeParentAcceptsSeveralRoots) {
  md5::MeshFile empty;
  auto e = Skeleton::build(empty, "empty.md5mesh");
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().to_string().find("empty.md5mesh: model has no joints"), std::string::npos);

  // Several roots (issue 14): this was an error ("joint 0 must be the only root"); now joint 2 is a
  // second root whose parent-relative bind pose is its model-space one.
  auto two_roots = make_chain_mesh(3);
  two_roots.joints[2].parent = -1;
  auto r = Skeleton::build(two_roots, "x");
  ASSERT_TRUE(r) << r.error().to_string();
  EXPECT_EQ((*r)->parents()[2], -1);
  EXPECT_EQ(std::vector<int>((*r)->roots().begin(), (*r)->roots().end()), (std::vector<int>{0, 2}));
  EXPECT_EQ((*r)->bind_local()[2].translation, (*r)->bind_model()[2].translation);
  EXPECT_EQ((*r)->bind_local()[2].rotation, (*r)->bind_model()[2].rotation);

  auto not_root = make_chain_mesh(3);
  not_root.joints[0].parent = 1;
  auto n = Skeleton::build(not_root, "x");
  ASSERT_FALSE(n);
  EXPECT_NE(n.error().message.find("joint 0 (\"j0\") must be the root"), std::string::npos) << n.error().message;

  auto forward = make_chain_mesh(3);
  forward.joints[1].parent = 2;
  auto f = Skeleton::build(forward, "x");
  ASSERT_FALSE(f);
  EXPECT_NE(f.error().message.find("does not precede"), std::string::npos) << f.error().message;
}

TEST(RigMesh, FlattensSharedWeightsAndSkinsTheBindPose) {
  auto model = build_model(make_chain_mesh(4), "chain");
  ASSERT_TRUE(model) << model.error().to_string();
  const Mesh& m = *model->mesh;
  EXPECT_EQ(m.num_vertices(), 8);
  EXPECT_EQ(m.num_triangles(), 12);
  EXPECT_EQ(m.num_influences(), 16);
  EXPECT_EQ(m.max_influences_per_vertex(), 2);
  // The corners were placed at x in {0, 30}, y, z in {-3, 3}: the bind pose must give them back.
  EXPECT_NEAR(m.bind_bounds().min.x, 0.0f, 1e-4f);
  EXPECT_NEAR(m.bind_bounds().max.x, 30.0f, 1e-4f);
  EXPECT_NEAR(m.bind_bounds().min.y, -3.0f, 1e-4f);
  EXPECT_NEAR(m.bind_bounds().max.z, 3.0f, 1e-4f);
  for (int c = 0; c < 8; ++c) {
    const Vec3 expect((c & 1) ? 30.0f : 0.0f, (c & 2) ? 3.0f : -3.0f, (c & 4) ? 3.0f : -3.0f);
    EXPECT_NEAR(glm::length(m.bind_positions()[size_t(c)] - expect), 0.0f, 1e-4f) << c;
  }
}

TEST(RigMesh, RejectsOutOfRangeIndices) {
  auto bad_joint = make_chain_mesh(3);
  bad_joint.meshes[0].weights[3].joint = 7;
  auto sk = Skeleton::build(bad_joint);
  ASSERT_TRUE(sk);
  EXPECT_FALSE(Mesh::build(bad_joint, **sk));

  auto bad_tri = make_chain_mesh(3);
  bad_tri.meshes[0].triangles[5][1] = 8;
  EXPECT_FALSE(Mesh::build(bad_tri, **sk));

  auto bad_range = make_chain_mesh(3);
  bad_range.meshes[0].vertices[7].weight_start = 15;  // 15 + 2 > 16 weights
  EXPECT_FALSE(Mesh::build(bad_range, **sk));
}

TEST(RigClip, RebasesTheRootAndKeepsKeyframes) {
  auto model = build_model(make_chain_mesh(4));
  ASSERT_TRUE(model);
  const auto anim = make_chain_anim(4, 5, 2.0f);
  auto clip = Clip::build(anim, *model->skeleton, "walk", "walk.md5anim");
  ASSERT_TRUE(clip) << clip.error().to_string();
  const Clip& c = **clip;
  EXPECT_EQ(c.name(), "walk");
  EXPECT_EQ(c.num_frames(), 5);
  EXPECT_FLOAT_EQ(c.duration(), 4.0f / 24.0f);
  // Root translation re-based on the baseframe (5, 1, 0): frame f is (2f, 0, 0).
  for (int f = 0; f < 5; ++f) {
    EXPECT_NEAR(glm::length(c.keyframe(f)[0].translation - Vec3(2.0f * float(f), 0, 0)), 0.0f, 1e-5f) << f;
    EXPECT_NEAR(rotation_angle_between(c.keyframe(f)[2].rotation,
                                       test::axis_angle(Vec3(0, 0, 1), 0.2f + 0.3f * float(f))),
                0.0f, 1e-5f);
  }
  EXPECT_NEAR(glm::length(c.total_delta() - Vec3(8, 0, 0)), 0.0f, 1e-5f);
  EXPECT_EQ(c.joint_flags()[1], 63);
}

TEST(RigClip, UnanimatedRootTranslationBecomesZeroAndBaseframeFillsTheRest) {
  auto model = build_model(make_chain_mesh(2));
  ASSERT_TRUE(model);
  md5::AnimFile a = make_chain_anim(2, 3, 1.0f);
  // Keep only joint 1's Qz animated: 1 component per frame.
  a.hierarchy[0].flags = 0;
  a.hierarchy[0].start = 0;
  a.hierarchy[1].flags = md5::kQz;
  a.hierarchy[1].start = 0;
  a.num_animated_components = 1;
  a.components = {0.0f, 0.1f, 0.2f};
  auto clip = Clip::build(a, *model->skeleton);
  ASSERT_TRUE(clip) << clip.error().to_string();
  const Clip& c = **clip;
  EXPECT_EQ(c.keyframe(2)[0].translation, Vec3(0.0f));  // Doom: unanimated root translation is 0
  EXPECT_EQ(c.keyframe(1)[1].translation, a.baseframe[1].position);
  const Quat q = c.keyframe(2)[1].rotation;
  EXPECT_FLOAT_EQ(q.z, 0.2f);
  EXPECT_FLOAT_EQ(q.x, a.baseframe[1].orientation.x);
  EXPECT_NEAR(q.w, -std::sqrt(1.0f - q.x * q.x - q.y * q.y - 0.04f), 1e-6f);
}

TEST(RigClip, RejectsAnIncompatibleSkeleton) {
  auto model = build_model(make_chain_mesh(4));
  ASSERT_TRUE(model);
  auto fewer = Clip::build(make_chain_anim(3), *model->skeleton, "", "a.md5anim");
  ASSERT_FALSE(fewer);
  EXPECT_EQ(fewer.error().to_string(), "a.md5anim: anim has 3 joints but the mesh has 4");

  auto renamed = make_chain_anim(4);
  renamed.hierarchy[2].name = "jx";
  auto r = Clip::build(renamed, *model->skeleton);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("joint 2: anim names it \"jx\" but the mesh names it \"j2\""), std::string::npos);

  auto reparented = make_chain_anim(4);
  reparented.hierarchy[3].parent = 1;
  EXPECT_FALSE(Clip::build(reparented, *model->skeleton));
}

TEST(RigClip, BoundsAtPositionIsTheUnionOfNeighbouringFrames) {
  auto model = build_model(make_chain_mesh(4));
  auto clip = Clip::build(make_chain_anim(4, 5), *model->skeleton);
  ASSERT_TRUE(clip);
  const Clip& c = **clip;
  const Aabb b = c.bounds_at(1.5f);
  EXPECT_FLOAT_EQ(b.min.x, 0.0f);   // frame 1's min
  EXPECT_FLOAT_EQ(b.max.x, 42.0f);  // frame 2's max
  EXPECT_FLOAT_EQ(c.bounds_at(2.0f).max.x, 42.0f);
  EXPECT_FLOAT_EQ(c.bounds_at(-3.0f).min.x, -1.0f);
  EXPECT_FLOAT_EQ(c.bounds_at(99.0f).max.x, 44.0f);
  EXPECT_EQ(c.centre_at(2.0f), Vec3(21.5f, 0.0f, 0.0f));
}

}  // namespace
}  // namespace guff
