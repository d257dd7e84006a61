// Skeletons with several roots (issue 14 item 1) through parse, rig, jobs, playback and tuning,
// against poses worked out by hand (tests/support/multi_root.h); and the positions of mesh/anim
// mismatch errors (item 2).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/md5/md5.h"
#include "guff/playback/transition.h"
#include "guff/rig/bounds_check.h"
#include "guff/rig/model.h"
#include "guff/tuning/shapes.h"
#include "md5/md5_test_util.h"
#include "support/multi_root.h"
#include "support/synthetic.h"

namespace guff {
namespace {

namespace mr = test::multi_root;
using md5::test::replace_once;

struct Rig {
  md5::MeshFile mesh_file;
  md5::AnimFile anim_file;
  Model model;
  std::shared_ptr<const Clip> clip;
};

Rig load(const std::string& mesh_text = mr::kMesh, const std::string& anim_text = mr::kAnim) {
  Rig r;
  auto mesh = md5::parse_mesh(mesh_text, "twin.md5mesh");
  EXPECT_TRUE(mesh) << mesh.error().to_string();
  if (!mesh) return r;
  r.mesh_file = *mesh;
  auto anim = md5::parse_anim(anim_text, "twin.md5anim");
  EXPECT_TRUE(anim) << anim.error().to_string();
  if (!anim) return r;
  r.anim_file = *anim;
  auto model = build_model(r.mesh_file, "twin.md5mesh");
  EXPECT_TRUE(model) << model.error().to_string();
  if (!model) return r;
  r.model = *model;
  auto clip = Clip::build(r.anim_file, *r.model.skeleton, "twin", "twin.md5anim");
  EXPECT_TRUE(clip) << clip.error().to_string();
  if (clip) r.clip = *clip;
  return r;
}

float angle_to_z_turn(const Quat& q, float degrees) {
  return rotation_angle_between(q, test::axis_angle(Vec3(0, 0, 1), glm::radians(degrees)));
}

TEST(MultiRoot, ParsesAndBuildsASkeletonWithThreeRoots) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  for (int j = 0; j < mr::kJoints; ++j) {
    EXPECT_EQ(r.mesh_file.joints[size_t(j)].parent, mr::kParents[size_t(j)]) << j;
    EXPECT_EQ(r.anim_file.hierarchy[size_t(j)].parent, mr::kParents[size_t(j)]) << j;
  }
  EXPECT_EQ(md5::check_compatible(r.mesh_file, r.anim_file), "");
  const Skeleton& sk = *r.model.skeleton;
  EXPECT_EQ(std::vector<int>(sk.parents().begin(), sk.parents().end()),
            std::vector<int>(mr::kParents.begin(), mr::kParents.end()));
  EXPECT_EQ(std::vector<int>(sk.roots().begin(), sk.roots().end()), (std::vector<int>{0, 3, 5}));
  EXPECT_EQ(std::vector<int>(r.clip->roots().begin(), r.clip->roots().end()), (std::vector<int>{0, 3, 5}));
  // Breadth first: the roots, then their children (body, tip), then arm.
  const auto order = sk.breadth_first_order();
  EXPECT_EQ(std::vector<int>(order.begin(), order.end()), (std::vector<int>{0, 3, 5, 1, 4, 2}));
  // A root's parent-relative bind pose is its model-space one.
  for (int j : {0, 3, 5}) {
    EXPECT_EQ(sk.bind_local()[size_t(j)].translation, sk.bind_model()[size_t(j)].translation) << j;
  }
  EXPECT_NEAR(glm::length(sk.bind_local()[4].translation - Vec3(0, 0, 5)), 0.0f, 1e-6f);
  // The bind-pose mesh, skinned across roots.
  ASSERT_EQ(r.model.mesh->num_vertices(), mr::kVertices);
  for (int v = 0; v < mr::kVertices; ++v)
    EXPECT_NEAR(glm::length(r.model.mesh->bind_positions()[size_t(v)] - mr::kBindVertices[size_t(v)]), 0.0f, 1e-5f)
        << v;
}

TEST(MultiRoot, SamplesRebasesOnlyJointZeroAndConcatenatesEveryRoot) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  const Clip& c = *r.clip;
  // Joint 0 re-based (x minus the baseframe's 5; its unanimated z = 3 becomes 0); the other roots
  // keep the file's translations (prop's y is animated, tag's is not).
  for (int f = 0; f < mr::kFrames; ++f) {
    EXPECT_EQ(c.keyframe(f)[0].translation, mr::kRootTranslation[size_t(f)]) << f;
    EXPECT_EQ(c.keyframe(f)[3].translation, Vec3(30.0f, 4.0f + 2.0f * float(f), 0.0f)) << f;
    EXPECT_EQ(c.keyframe(f)[5].translation, Vec3(0.0f, -8.0f, 2.0f)) << f;
  }
  EXPECT_EQ(c.total_delta(), Vec3(4, 0, 0));

  std::vector<Transform> local(mr::kJoints), model(mr::kJoints);
  std::vector<JointMatrix> palette(mr::kJoints);
  std::vector<Vec3> positions(mr::kVertices);
  for (int f = 0; f < mr::kFrames; ++f) {
    ASSERT_TRUE((SampleJob{&c, static_cast<float>(f), local}.run()));
    ASSERT_TRUE((LocalToModelJob{r.model.skeleton.get(), local, model}.run()));
    for (int j = 0; j < mr::kJoints; ++j) {
      EXPECT_NEAR(glm::length(model[size_t(j)].translation - mr::kJointPositions[size_t(f)][size_t(j)]), 0.0f, 1e-5f)
          << "frame " << f << " joint " << j;
      EXPECT_LT(angle_to_z_turn(model[size_t(j)].rotation, mr::kJointDegreesAboutZ[size_t(f)][size_t(j)]), 1e-5f)
          << "frame " << f << " joint " << j;
    }
    ASSERT_TRUE((SkinJob{r.model.mesh.get(), model, palette, positions, {}}.run()));
    for (int v = 0; v < mr::kVertices; ++v)
      EXPECT_NEAR(glm::length(positions[size_t(v)] - mr::kVertexPositions[size_t(f)][size_t(v)]), 0.0f, 1e-5f)
          << "frame " << f << " vertex " << v;
  }
  // Half way between keyframes 1 and 2: prop turns 135 degrees and slides to y = 7.
  ASSERT_TRUE((SampleJob{&c, 1.5f, local}.run()));
  ASSERT_TRUE((LocalToModelJob{r.model.skeleton.get(), local, model}.run()));
  EXPECT_NEAR(glm::length(model[3].translation - Vec3(30, 7, 0)), 0.0f, 1e-5f);
  EXPECT_LT(angle_to_z_turn(model[4].rotation, 135.0f), 1e-5f);
  EXPECT_NEAR(glm::length(model[4].translation - Vec3(30, 7, 5)), 0.0f, 1e-5f);
}

TEST(MultiRoot, TheRootTransformMovesEveryRoot) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  std::vector<Transform> local(mr::kJoints), model(mr::kJoints);
  ASSERT_TRUE((SampleJob{r.clip.get(), 1.0f, local}.run()));
  LocalToModelJob l2m{r.model.skeleton.get(), local, model};
  l2m.root = Transform{Vec3(100, 0, 0), test::axis_angle(Vec3(0, 0, 1), glm::radians(90.0f))};
  ASSERT_TRUE(l2m.run());
  // A world placement turns (x, y, z) into (100 - y, x, z) for every joint, whatever its root.
  for (int j = 0; j < mr::kJoints; ++j) {
    const Vec3 p = mr::kJointPositions[1][size_t(j)];
    EXPECT_NEAR(glm::length(model[size_t(j)].translation - Vec3(100 - p.y, p.x, p.z)), 0.0f, 1e-4f) << j;
  }
}

TEST(MultiRoot, PlaybackTakesRootMotionFromJointZeroAndPositionsEveryRoot) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  const std::vector<int> counts = {0, 0};  // playback frame p is keyframe p
  const std::vector<playback::Sequence> seqs = {playback::Sequence("still", r.clip, counts, true, false),
                                                playback::Sequence("moving", r.clip, counts, true, true)};
  // Root motion is joint 0's; the bounds of a root-motion sequence are Doom's bounds query.
  EXPECT_EQ(seqs[1].root_translation(2.0), Vec3(4, 0, 0));
  const Aabb moving = seqs[1].bounds(2.0);
  EXPECT_EQ(moving.min, Vec3(-2, 0, 5));
  EXPECT_EQ(moving.max, Vec3(26, 7, 20));
  EXPECT_EQ(seqs[0].bounds(2.0).min, Vec3(2, 0, 5));

  // A blend from "still" at frame 2 into "moving" at frame 0 with positioning: the offset moves the
  // following pose's centre onto the current one's, on every root; joint 0 loses its translation
  // (root motion), the other roots keep theirs.
  playback::Animator a;
  a.play(seqs, 0, 2.0);
  playback::BlendParams params;
  params.blend_frames = 4;
  std::vector<Transform> last(mr::kJoints), frozen(mr::kJoints), cur(mr::kJoints), fol(mr::kJoints);
  ASSERT_TRUE(a.begin(seqs, 1, params, playback::BlendPolicy::kInterrupt, last, frozen));
  const Vec3 offset = a.blend.offset;
  // Centres (x, y): current box (2..30, 0..7) -> (16, 3.5); following box at frame 0 (0..30, 0..5)
  // -> (15, 2.5).
  EXPECT_EQ(offset, Vec3(1.0f, 1.0f, 0.0f));
  ASSERT_GE(a.evaluate_sides(seqs, frozen, cur, fol), 0.0f);
  EXPECT_EQ(fol[0].translation, offset);
  EXPECT_EQ(fol[3].translation, Vec3(31, 5, 0));
  EXPECT_EQ(fol[5].translation, Vec3(1, -7, 2));
  EXPECT_EQ(fol[1].translation, Vec3(0, 0, 10));  // not a root: unchanged
  EXPECT_EQ(cur[3].translation, Vec3(30, 8, 0));
  EXPECT_EQ(cur[0].translation, Vec3(4, 0, 0));
}

TEST(MultiRoot, TuningShapesTheKeyframesAsSkinned) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  tuning::PoseShaper shaper(*r.model.skeleton, r.model.mesh.get());
  const tuning::KeyframeShapes shapes = tuning::shape_keyframes(shaper, *r.clip);
  ASSERT_EQ(shapes.num_frames, mr::kFrames);
  for (int f = 0; f < mr::kFrames; ++f)
    for (int v = 0; v < mr::kVertices; ++v)
      EXPECT_NEAR(glm::length(shapes.frame(f)[size_t(v)] - mr::kVertexPositions[size_t(f)][size_t(v)]), 0.0f, 1e-5f);
  // Without a mesh: the joint origins.
  tuning::PoseShaper bones(*r.model.skeleton, nullptr);
  const tuning::KeyframeShapes joints = tuning::shape_keyframes(bones, *r.clip);
  for (int j = 0; j < mr::kJoints; ++j)
    EXPECT_NEAR(glm::length(joints.frame(2)[size_t(j)] - mr::kJointPositions[2][size_t(j)]), 0.0f, 1e-5f) << j;
}

// ---- item 2: mismatch errors point into the anim -------------------------------------------------

std::string fit_error(const std::string& anim_text) {
  const Rig r = load();
  auto anim = md5::parse_anim(anim_text, "twin.md5anim");
  EXPECT_TRUE(anim) << anim.error().to_string();
  if (!anim || !r.model.skeleton) return "";
  auto clip = Clip::build(*anim, *r.model.skeleton, "twin", "twin.md5anim");
  EXPECT_FALSE(clip);
  return clip ? std::string() : clip.error().to_string();
}

TEST(MultiRoot, MismatchErrorsNameTheAnimsLineAndColumn) {
  // Joint count: the numJoints count.
  std::string fewer = replace_once(mr::kAnim, "numJoints 6", "numJoints 5");
  fewer = replace_once(fewer, "\t\"tag\" -1 0 0\n", "");
  fewer = replace_once(fewer, "\t( 0 -8 2 ) ( 0 0 0 )\n", "");
  EXPECT_EQ(fit_error(fewer), "twin.md5anim:4:11: anim has 5 joints but the mesh has 6");
  // A name differs: the joint's name on its hierarchy line.
  EXPECT_EQ(fit_error(replace_once(mr::kAnim, "\t\"tip\" 3 0 0", "\t\"Tip\" 3 0 0")),
            "twin.md5anim:12:2: joint 4: anim names it \"Tip\" but the mesh names it \"tip\"");
  // A parent differs (a root in the mesh, a child in the anim): the parent index.
  EXPECT_EQ(fit_error(replace_once(mr::kAnim, "\t\"tag\" -1 0 0", "\t\"tag\"  4 0 0")),
            "twin.md5anim:13:9: joint 5 (\"tag\"): anim parent 4 but mesh parent -1");
  EXPECT_EQ(fit_error(replace_once(mr::kAnim, "\t\"prop\" -1 34 2", "\t\"prop\" 2 34 2")),
            "twin.md5anim:11:9: joint 3 (\"prop\"): anim parent 2 but mesh parent -1");
}

// ---- item 3: bounds about the origin and keyframe vertices against the file's boxes ---------------

TEST(MultiRootBounds, OriginBoundsAreDoomsBoundsQuery) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  // idMD5Anim::GetBounds: the file's box minus joint 0's re-based translation.
  for (int f = 0; f < mr::kFrames; ++f) {
    const Aabb b = r.clip->origin_bounds_at(static_cast<float>(f));
    EXPECT_EQ(b.min, r.clip->frame_bounds(f).min - mr::kRootTranslation[size_t(f)]) << f;
    EXPECT_EQ(b.max, r.clip->frame_bounds(f).max - mr::kRootTranslation[size_t(f)]) << f;
  }
  // Between keyframes: the union of the two boxes minus the lerped root translation.
  const Aabb half = r.clip->origin_bounds_at(0.5f);
  EXPECT_EQ(half.min, Vec3(-1, 0, 5));
  EXPECT_EQ(half.max, Vec3(29, 6, 20));
}

TEST(MultiRootBounds, AFileWhoseBoxesHoldTheMeshGivesNoWarning) {
  const Rig r = load();
  ASSERT_TRUE(r.clip);
  const KeyframeBoundsCheck c = check_keyframe_bounds(r.model, *r.clip);
  // The bind-pose mesh is 30 units wide: tolerance 0.01 + 1% of 30.
  EXPECT_FLOAT_EQ(c.tolerance, kBoundsToleranceAbsolute + kBoundsToleranceRelative * 30.0f);
  EXPECT_EQ(c.frames_outside, 0);
  EXPECT_EQ(c.worst_frame, -1);
  EXPECT_TRUE(keyframe_bounds_warnings(r.model, *r.clip, r.anim_file, "twin.md5anim").empty());
  // Within the tolerance: a box 0.3 units short of vertex 1 at frame 1 (x = 4) is still fine.
  const Rig near = load(mr::kMesh, replace_once(mr::kAnim, "( 3 0 5 ) ( 29 6 20 )", "( 3.3 0 5 ) ( 29 6 20 )"));
  ASSERT_TRUE(near.clip);
  EXPECT_EQ(check_keyframe_bounds(near.model, *near.clip).frames_outside, 0);
}

TEST(MultiRootBounds, VerticesOutsideTheFilesBoxesAreAWarningAtTheBoundsLine) {
  // A degenerate box (min.x == max.x, as some exporters write) at frame 2: vertex 1 (x = 2) lies
  // 15 units outside it, vertex 2 (x = 30) 13.
  const Rig r = load(mr::kMesh, replace_once(mr::kAnim, "( 2 0 5 ) ( 30 7 20 )", "( 17 0 5 ) ( 17 7 20 )"));
  ASSERT_TRUE(r.clip);
  const KeyframeBoundsCheck c = check_keyframe_bounds(r.model, *r.clip);
  EXPECT_EQ(c.frames_outside, 1);
  EXPECT_EQ(c.worst_frame, 2);
  EXPECT_EQ(c.worst_vertex, 1);
  EXPECT_NEAR(c.worst_distance, 15.0f, 1e-4f);
  const auto w = keyframe_bounds_warnings(r.model, *r.clip, r.anim_file, "twin.md5anim");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].to_string(),
            "twin.md5anim:18:2: frame 2: skinned vertex 1 at (2, 0, 20) lies 15 units outside the file's bounds "
            "(17, 0, 5) .. (17, 7, 20); 1 of 3 keyframes have vertices more than the tolerance 0.31 outside their "
            "box (Doom culls with these boxes)");
  // An edited clip: frame 0's box left where the root was before re-basing (baseframe x = 5):
  // two keyframes out, the worst still frame 2.
  const Rig edited =
      load(mr::kMesh, replace_once(replace_once(mr::kAnim, "( 2 0 5 ) ( 30 7 20 )", "( 17 0 5 ) ( 17 7 20 )"),
                                   "( 0 0 5 ) ( 30 5 20 )", "( 5 0 8 ) ( 35 5 23 )"));
  ASSERT_TRUE(edited.clip);
  const KeyframeBoundsCheck e = check_keyframe_bounds(edited.model, *edited.clip);
  EXPECT_EQ(e.frames_outside, 2);
  EXPECT_EQ(e.worst_frame, 2);
  // A model without a mesh cannot be checked: no warning.
  Model bones{edited.model.skeleton, nullptr};
  EXPECT_EQ(check_keyframe_bounds(bones, *edited.clip).frames_outside, 0);
}

}  // namespace
}  // namespace guff
