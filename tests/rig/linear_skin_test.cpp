// The MD5 -> linear-blend skin conversion (guff/rig/linear_skin.h): the layout of what it makes
// (weights sorted, normalised, padded; inverse bind matrices; bind positions and normals as the
// runtime computes them), and its error, recomputed here independently: Doom's skin from the
// runtime's SkinJob, LBS in double precision from the skeleton's bind pose, over the bind pose and
// every keyframe of every clip of the sample soldier and Bob, and BoarMan's bind pose plus random
// poses (it has no clip). The reported error must be the true maximum.
#include "guff/rig/linear_skin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "guff/jobs/jobs.h"
#include "guff/rig/model.h"
#include "guff/sample/soldier.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace guff {
namespace {

struct Asset {
  std::string name;
  Model model;
  std::vector<std::shared_ptr<const Clip>> clips;
  std::vector<const Clip*> clip_ptrs() const {
    std::vector<const Clip*> out;
    for (const auto& c : clips) out.push_back(c.get());
    return out;
  }
};

Asset soldier() {
  Asset a;
  a.name = "soldier";
  const sample::SampleCharacter s = sample::make_soldier();
  auto m = build_model(s.mesh, "soldier.md5mesh");
  EXPECT_TRUE(m.ok());
  a.model = *m;
  for (const sample::SampleClip& c : s.clips) {
    auto clip = Clip::build(c.anim, *a.model.skeleton, c.name);
    EXPECT_TRUE(clip.ok()) << c.name;
    if (clip.ok()) a.clips.push_back(*clip);
  }
  return a;
}

Asset real_asset(const std::string& mesh, const std::string& anim) {
  Asset a;
  a.name = mesh;
  auto m = load_model(test::md5_data_dir() + "/" + mesh);
  EXPECT_TRUE(m.ok()) << m.error().to_string();
  if (m.ok()) a.model = *m;
  if (!anim.empty() && m.ok()) {
    auto clip = load_clip(test::md5_data_dir() + "/" + anim, *a.model.skeleton);
    EXPECT_TRUE(clip.ok()) << clip.error().to_string();
    if (clip.ok()) a.clips.push_back(*clip);
  }
  return a;
}

// ---- the independent reference -------------------------------------------------------------

using DVec3 = glm::dvec3;

DVec3 rotate_d(const Quat& q, const DVec3& v) {
  const glm::dquat d(double(q.w), double(q.x), double(q.y), double(q.z));
  return d * v;
}

// LBS in double: p = sum_k w_k (t_M + R_M R_B^-1 (v - t_B)), from the skeleton's bind pose (not the
// skin's inverse_bind matrices) and the model pose.
DVec3 lbs_double(const LinearSkin& skin, const Skeleton& sk, std::span<const Transform> model, size_t v) {
  DVec3 acc(0.0);
  const DVec3 p(skin.positions[v]);
  for (int k = 0; k < LinearSkin::kInfluences; ++k) {
    const double w = skin.weights[v][k];
    if (w == 0.0) continue;
    const size_t j = skin.joints[v][size_t(k)];
    const Transform& b = sk.bind_model()[j];
    const DVec3 joint_space = rotate_d(glm::conjugate(b.rotation), p - DVec3(b.translation));
    acc += w * (DVec3(model[j].translation) + rotate_d(model[j].rotation, joint_space));
  }
  return acc;
}

struct Measured {
  double max_error = 0.0;  // |LBS (double) - SkinJob|
  double max_coordinate = 0.0;
  int poses = 0;
};

void measure_pose(const Asset& a, const LinearSkin& skin, std::span<const Transform> model, Measured& m) {
  const Mesh& mesh = *a.model.mesh;
  std::vector<JointMatrix> palette(size_t(mesh.num_joints()));
  std::vector<Vec3> doom(size_t(mesh.num_vertices()));
  SkinJob job;
  job.mesh = &mesh;
  job.model = model;
  job.palette = palette;
  job.positions = doom;
  ASSERT_TRUE(job.run());
  ++m.poses;
  for (size_t v = 0; v < doom.size(); ++v) {
    const DVec3 d = lbs_double(skin, *a.model.skeleton, model, v) - DVec3(doom[v]);
    m.max_error = std::max(m.max_error, glm::length(d));
    for (int c = 0; c < 3; ++c) m.max_coordinate = std::max(m.max_coordinate, std::fabs(double(doom[v][c])));
  }
}

// The bind pose and every keyframe of every clip, as the runtime's jobs make them.
Measured measure_clips(const Asset& a, const LinearSkin& skin) {
  Measured m;
  const Skeleton& sk = *a.model.skeleton;
  measure_pose(a, skin, sk.bind_model(), m);
  std::vector<Transform> local(size_t(sk.num_joints())), model(local.size());
  for (const auto& clip : a.clips) {
    for (int f = 0; f < clip->num_frames(); ++f) {
      SampleJob sample;
      sample.clip = clip.get();
      sample.position = static_cast<float>(f);
      sample.output = local;
      EXPECT_TRUE(sample.run());
      LocalToModelJob l2m;
      l2m.skeleton = &sk;
      l2m.local = local;
      l2m.model = model;
      EXPECT_TRUE(l2m.run());
      measure_pose(a, skin, model, m);
    }
  }
  return m;
}

// The float LBS and the float Doom skin each round every coordinate a few times: the reported
// maximum and the independent one may differ by that much (2^-20 of the largest coordinate, 16 ulp).
double rounding_allowance(const Measured& m) { return std::ldexp(m.max_coordinate, -20); }

void check_conversion(const Asset& a) {
  ASSERT_TRUE(a.model.mesh && a.model.skeleton);
  auto skin = make_linear_skin(*a.model.mesh, *a.model.skeleton);
  ASSERT_TRUE(skin.ok()) << skin.error().to_string();
  const auto clips = a.clip_ptrs();
  const ConversionError reported = measure_conversion_error(*skin, *a.model.mesh, *a.model.skeleton, clips);
  const Measured measured = measure_clips(a, *skin);
  EXPECT_EQ(reported.poses, measured.poses);
  EXPECT_EQ(reported.clips, static_cast<int>(a.clips.size()));
  const double allowance = rounding_allowance(measured);
  EXPECT_LE(measured.max_error, double(reported.max_error) + allowance);
  EXPECT_GE(measured.max_error, double(reported.max_error) - allowance);
  std::printf(
      "[ %s: %d poses x %d vertices (%d with more than 4 weights); conversion error reported %.6g, "
      "independent %.6g (allowance %.2g), worst at %s vertex %d ]\n",
      a.name.c_str(), measured.poses, a.model.mesh->num_vertices(), skin->truncated_vertices,
      double(reported.max_error), measured.max_error, allowance, reported.worst_pose.c_str(), reported.worst_vertex);
}

// ---- tests -----------------------------------------------------------------------------------

TEST(LinearSkin, SoldierLayoutBindPositionsNormalsAndInverseBind) {
  const Asset a = soldier();
  const Mesh& mesh = *a.model.mesh;
  const Skeleton& sk = *a.model.skeleton;
  auto skin = make_linear_skin(mesh, sk);
  ASSERT_TRUE(skin.ok());
  const size_t nv = size_t(mesh.num_vertices());
  ASSERT_EQ(skin->num_joints, sk.num_joints());
  ASSERT_EQ(skin->inverse_bind.size(), size_t(sk.num_joints()));
  ASSERT_EQ(skin->positions.size(), nv);
  ASSERT_EQ(skin->normals.size(), nv);
  ASSERT_EQ(skin->joints.size(), nv);
  ASSERT_EQ(skin->weights.size(), nv);
  EXPECT_EQ(skin->truncated_vertices, 0);  // the soldier has 1..3 weights per vertex

  // Bind positions and normals: what SkinJob computes at the bind pose (up to its kernel's rounding).
  std::vector<JointMatrix> palette(size_t(sk.num_joints()));
  std::vector<Vec3> positions(nv), normals(nv);
  SkinJob job;
  job.mesh = &mesh;
  job.model = sk.bind_model();
  job.palette = palette;
  job.positions = positions;
  job.normals = normals;
  ASSERT_TRUE(job.run());
  for (size_t v = 0; v < nv; ++v) {
    EXPECT_LE(glm::length(skin->positions[v] - mesh.bind_positions()[v]), 1e-4f) << v;
    EXPECT_LE(glm::length(skin->normals[v] - normals[v]), 1e-4f) << v;
    EXPECT_NEAR(glm::length(skin->normals[v]), 1.0f, 1e-5f) << v;
  }

  // Weights: sorted descending, sum 1, the padding (joint 0, weight 0); the kept joints are the
  // vertex's own, with its biases renormalised.
  const auto offsets = mesh.influence_offsets();
  for (size_t v = 0; v < nv; ++v) {
    const Vec4 w = skin->weights[v];
    EXPECT_NEAR(w.x + w.y + w.z + w.w, 1.0f, 1e-6f) << v;
    EXPECT_TRUE(w.x >= w.y && w.y >= w.z && w.z >= w.w && w.w >= 0.0f) << v;
    const uint32_t count = offsets[v + 1] - offsets[v];
    for (uint32_t k = 0; k < 4; ++k) {
      if (k >= count) {
        EXPECT_EQ(w[glm::length_t(k)], 0.0f) << v;
        EXPECT_EQ(skin->joints[v][k], 0) << v;
        continue;
      }
      bool found = false;
      for (uint32_t i = offsets[v]; i < offsets[v + 1]; ++i) found |= mesh.influences()[i].joint == skin->joints[v][k];
      EXPECT_TRUE(found) << "vertex " << v << " slot " << k;
    }
  }

  // inverse_bind[j] * B_j is the identity.
  for (int j = 0; j < sk.num_joints(); ++j) {
    const Mat3x4 id = skin->inverse_bind[size_t(j)] * to_mat3x4(sk.bind_model()[size_t(j)]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(id.m[r][c], r == c ? 1.0f : 0.0f, 1e-4f) << j << " " << r << c;
  }
  // Deterministic: a second conversion gives the same bits.
  auto again = make_linear_skin(mesh, sk);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->positions, skin->positions);
  EXPECT_EQ(again->normals, skin->normals);
  EXPECT_EQ(again->weights, skin->weights);
}

TEST(LinearSkin, SoldierConversionErrorIsTheTrueMaximum) { check_conversion(soldier()); }

TEST(LinearSkin, BobConversionErrorIsTheTrueMaximum) {
  GUFF_REQUIRE_MD5_DATA();
  check_conversion(real_asset("Bob.md5mesh", "Bob.md5anim"));
}

// BoarMan comes without an animation: the reported figure is its bind pose's (where LBS equals the
// bind positions by construction); random poses show what the conversion does to it in motion.
TEST(LinearSkin, BoarManConversionErrorBindPoseAndRandomPoses) {
  GUFF_REQUIRE_MD5_DATA();
  const Asset a = real_asset("BoarMan.md5mesh", "");
  check_conversion(a);
  auto skin = make_linear_skin(*a.model.mesh, *a.model.skeleton);
  ASSERT_TRUE(skin.ok());
  const Skeleton& sk = *a.model.skeleton;
  std::mt19937 rng(9u);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Measured m;
  std::vector<Transform> local(sk.bind_local().begin(), sk.bind_local().end()), model(local.size());
  for (int pose = 0; pose < 32; ++pose) {
    for (size_t j = 0; j < local.size(); ++j) {
      const Vec3 axis = glm::normalize(Vec3(u(rng), u(rng), u(rng)) + Vec3(1e-3f));
      local[j].rotation = sk.bind_local()[j].rotation * glm::angleAxis(0.5f * u(rng), axis);  // up to ~29 degrees
    }
    LocalToModelJob l2m;
    l2m.skeleton = &sk;
    l2m.local = local;
    l2m.model = model;
    ASSERT_TRUE(l2m.run());
    measure_pose(a, *skin, model, m);
  }
  std::printf("[ BoarMan.md5mesh: 32 random poses (each joint turned up to 29 deg): conversion error %.6g ]\n",
              m.max_error);
}

// A hand-made mesh: one vertex with five weights whose offsets disagree. The largest four are kept
// (ties in file order) and renormalised; the error is zero in the bind pose, and in a pose that
// moves one joint it is exactly what the formulas say.
TEST(LinearSkin, FiveInconsistentWeightsKeepTheLargestFour) {
  md5::MeshFile f;
  for (int j = 0; j < 3; ++j) {
    md5::MeshJoint joint;
    joint.name = "j" + std::to_string(j);
    joint.parent = j - 1;
    joint.position = Vec3(float(j) * 10.0f, 0.0f, 0.0f);  // orientation (0 0 0): the identity
    f.joints.push_back(joint);
  }
  md5::MeshPart part;
  part.shader = "s";
  part.vertices = {{Vec2(0.0f), 0, 5}, {Vec2(0.0f), 5, 1}, {Vec2(0.0f), 6, 1}};
  part.triangles.push_back({0, 1, 2});
  // Biases 0.1 0.3 0.2 0.3 0.1: kept 0.3 (j1), 0.3 (j2), 0.2 (j0), 0.1 (the first 0.1: j0); the
  // last weight (j1, 0.1) is dropped.
  part.weights = {{0, 0.1f, Vec3(1, 0, 0)}, {1, 0.3f, Vec3(0, 1, 0)}, {0, 0.2f, Vec3(0, 0, 1)},
                  {2, 0.3f, Vec3(1, 1, 0)}, {1, 0.1f, Vec3(0, 0, 5)}, {1, 1.0f, Vec3(0, 0, 0)},
                  {2, 1.0f, Vec3(0, 3, 0)}};
  f.meshes.push_back(part);
  auto model = build_model(f, "hand.md5mesh");
  ASSERT_TRUE(model.ok()) << model.error().to_string();
  auto skin = make_linear_skin(*model->mesh, *model->skeleton);
  ASSERT_TRUE(skin.ok());
  EXPECT_EQ(skin->truncated_vertices, 1);
  EXPECT_EQ(skin->joints[0], (std::array<uint16_t, 4>{1, 2, 0, 0}));
  const float sum = 0.3f + 0.3f + 0.2f + 0.1f;
  EXPECT_FLOAT_EQ(skin->weights[0].x, 0.3f / sum);
  EXPECT_FLOAT_EQ(skin->weights[0].y, 0.3f / sum);
  EXPECT_FLOAT_EQ(skin->weights[0].z, 0.2f / sum);
  EXPECT_FLOAT_EQ(skin->weights[0].w, 0.1f / sum);
  EXPECT_EQ(skin->joints[1], (std::array<uint16_t, 4>{1, 0, 0, 0}));
  EXPECT_EQ(skin->weights[1], Vec4(1.0f, 0.0f, 0.0f, 0.0f));
  // Doom's bind pose: 0.1 (1,0,0) + 0.3 (10,1,0) + 0.2 (0,0,1) + 0.3 (21,1,0) + 0.1 (10,0,5).
  EXPECT_NEAR(skin->positions[0].x, 10.4f, 1e-5f);
  EXPECT_NEAR(skin->positions[0].y, 0.6f, 1e-5f);
  EXPECT_NEAR(skin->positions[0].z, 0.7f, 1e-5f);
  EXPECT_EQ(skin->positions[2], Vec3(20.0f, 3.0f, 0.0f));

  // A one-frame clip that lifts j2 by 10 along z: Doom moves vertex 0 by 0.3 * 10, LBS by
  // 10 * 0.3 / 0.9; vertices 1 and 2 are rigid. The error is 10 * (1/3 - 0.3) = 1/3.
  md5::AnimFile anim;
  anim.num_frames = 1;
  anim.bounds.push_back(Aabb{Vec3(0.0f), Vec3(1.0f)});
  for (int j = 0; j < 3; ++j) {
    anim.hierarchy.push_back({"j" + std::to_string(j), j - 1, 0, 0});
    anim.baseframe.push_back({Vec3(j == 0 ? 0.0f : 10.0f, 0.0f, j == 2 ? 10.0f : 0.0f), Vec3(0.0f)});
  }
  auto clip = Clip::build(anim, *model->skeleton, "lift");
  ASSERT_TRUE(clip.ok()) << clip.error().to_string();
  const Clip* clips[] = {clip->get()};
  const ConversionError e = measure_conversion_error(*skin, *model->mesh, *model->skeleton, clips);
  EXPECT_EQ(e.poses, 2);
  EXPECT_EQ(e.clips, 1);
  EXPECT_NEAR(e.max_error, 10.0f * (1.0f / 3.0f - 0.3f), 1e-5f);
  EXPECT_EQ(e.worst_pose, "clip lift keyframe 0");
  EXPECT_EQ(e.worst_vertex, 0);
  // Without the clip: the bind pose alone, where LBS is the bind positions.
  const ConversionError bind_only = measure_conversion_error(*skin, *model->mesh, *model->skeleton, {});
  EXPECT_EQ(bind_only.poses, 1);
  EXPECT_LE(bind_only.max_error, 1e-5f);
}

TEST(LinearSkin, JobIsAllocationFreeAndChecksItsInputs) {
  const Asset a = soldier();
  auto skin = make_linear_skin(*a.model.mesh, *a.model.skeleton);
  ASSERT_TRUE(skin.ok());
  const auto bind = a.model.skeleton->bind_model();
  std::vector<Mat3x4> palette(bind.size());
  std::vector<Vec3> out(skin->positions.size());
  LinearSkinJob job;
  job.skin = &*skin;
  job.model = bind;
  job.palette = palette;
  job.positions = out;
  {
    test::AllocationCounter counter;
    ASSERT_TRUE(job.run());
    EXPECT_EQ(counter.count(), 0u);
  }
  for (size_t v = 0; v < out.size(); ++v) EXPECT_LE(glm::length(out[v] - skin->positions[v]), 1e-4f) << v;
  LinearSkinJob small = job;
  small.palette = std::span<Mat3x4>(palette).first(3);
  EXPECT_FALSE(small.run());
  small = job;
  small.positions = std::span<Vec3>(out).first(10);
  EXPECT_FALSE(small.run());
  test::AllocationCounter control;
  std::vector<int> v(10);
  asm volatile("" : : "g"(v.data()) : "memory");
  EXPECT_GE(control.count(), 1u);
}

}  // namespace
}  // namespace guff
