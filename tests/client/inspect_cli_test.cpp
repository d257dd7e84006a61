// `guff inspect` through the real binary: the summary, the guff.inspect.v1 JSON, and errors.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "guff/jobs/jobs.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"
#include "support/multi_root.h"
#include "support/synthetic.h"
#include "support/test_support.h"

namespace guff {
namespace {

using google::protobuf::ListValue;
using google::protobuf::Struct;
using google::protobuf::Value;

Struct parse_json(const std::string& text) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &s);
  EXPECT_TRUE(status.ok()) << status.ToString() << "\n" << text.substr(0, 400);
  return s;
}

const Value& at(const Struct& s, const std::string& key) {
  static const Value kNull;
  const auto it = s.fields().find(key);
  EXPECT_NE(it, s.fields().end()) << "missing key " << key;
  return it == s.fields().end() ? kNull : it->second;
}

Vec3 vec3(const Value& v) {
  const ListValue& l = v.list_value();
  EXPECT_EQ(l.values_size(), 3);
  if (l.values_size() != 3) return Vec3(NAN);
  return Vec3(static_cast<float>(l.values(0).number_value()), static_cast<float>(l.values(1).number_value()),
              static_cast<float>(l.values(2).number_value()));
}

std::string guff() { return test::bin_path("guff"); }

// A small model and animation written by our writer, so the test needs no external data.
struct ChainFiles {
  std::string mesh, anim;
};
ChainFiles write_chain() {
  const std::string dir = test::temp_dir("inspect");
  ChainFiles f{dir + "/chain.md5mesh", dir + "/chain.md5anim"};
  std::ofstream(f.mesh) << md5::write_mesh(test::make_chain_mesh(4));
  std::ofstream(f.anim) << md5::write_anim(test::make_chain_anim(4, 5, 2.0f));
  return f;
}

TEST(InspectCli, JsonFollowsTheSchemaAndMatchesTheCore) {
  const ChainFiles f = write_chain();
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim + " --frames 0,3 --json", &out, &err),
            0)
      << err;
  const Struct doc = parse_json(out);
  EXPECT_EQ(at(doc, "format").string_value(), "guff.inspect.v1");
  const Struct& mesh = at(doc, "mesh").struct_value();
  const ListValue& joints = at(mesh, "joints").list_value();
  ASSERT_EQ(joints.values_size(), 4);
  EXPECT_EQ(at(joints.values(0).struct_value(), "name").string_value(), "j0");
  EXPECT_EQ(at(joints.values(0).struct_value(), "parent").number_value(), -1);
  EXPECT_EQ(at(joints.values(3).struct_value(), "parent").number_value(), 2);
  const ListValue& q = at(joints.values(2).struct_value(), "orientation").list_value();
  ASSERT_EQ(q.values_size(), 4);  // x y z w, w <= 0 by Doom's rule
  EXPECT_LE(q.values(3).number_value(), 0.0);
  const ListValue& meshes = at(mesh, "meshes").list_value();
  ASSERT_EQ(meshes.values_size(), 1);
  const Struct& m0 = meshes.values(0).struct_value();
  EXPECT_EQ(at(m0, "shader").string_value(), "box");
  EXPECT_EQ(at(m0, "vertices").list_value().values_size(), 8);
  EXPECT_EQ(at(m0, "uvs").list_value().values_size(), 8);
  EXPECT_EQ(at(m0, "triangles").list_value().values_size(), 12);
  // Corner 1 of the box was built at (30, -3, -3).
  EXPECT_NEAR(glm::length(vec3(at(m0, "vertices").list_value().values(1)) - Vec3(30, -3, -3)), 0.0f, 1e-4f);

  const Struct& anim = at(doc, "anim").struct_value();
  EXPECT_EQ(at(anim, "frame_rate").number_value(), 24);
  EXPECT_EQ(at(anim, "num_frames").number_value(), 5);
  EXPECT_EQ(at(anim, "num_joints").number_value(), 4);
  const ListValue& frames = at(anim, "frames").list_value();
  ASSERT_EQ(frames.values_size(), 2);
  const Struct& f3 = frames.values(1).struct_value();
  EXPECT_EQ(at(f3, "frame").number_value(), 3);
  // Root re-based on the baseframe and moving 2 units per frame: at keyframe 3 it is at x = 6.
  const ListValue& fj = at(f3, "joints").list_value();
  ASSERT_EQ(fj.values_size(), 4);
  EXPECT_NEAR(vec3(at(fj.values(0).struct_value(), "position")).x, 6.0f, 1e-4f);
  // The skinned vertices equal what the core computes for that keyframe.
  auto model = load_model(f.mesh);
  ASSERT_TRUE(model);
  auto clip = load_clip(f.anim, *model->skeleton);
  ASSERT_TRUE(clip);
  std::vector<Transform> local(4), pose(4);
  std::vector<JointMatrix> palette(4);
  std::vector<Vec3> positions(8);
  SampleJob{clip->get(), 3.0f, local}.run();
  LocalToModelJob l2m;
  l2m.skeleton = model->skeleton.get();
  l2m.local = local;
  l2m.model = pose;
  l2m.run();
  SkinJob skin;
  skin.mesh = model->mesh.get();
  skin.model = pose;
  skin.palette = palette;
  skin.positions = positions;
  skin.run();
  const ListValue& verts = at(f3, "vertices").list_value();
  ASSERT_EQ(verts.values_size(), 1);  // one list per mesh
  ASSERT_EQ(verts.values(0).list_value().values_size(), 8);
  for (int v = 0; v < 8; ++v)
    EXPECT_NEAR(glm::length(vec3(verts.values(0).list_value().values(v)) - positions[size_t(v)]), 0.0f, 1e-4f) << v;
}

TEST(InspectCli, HumanSummaryNamesTheCounts) {
  const ChainFiles f = write_chain();
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim, &out, &err), 0) << err;
  EXPECT_NE(out.find("4 joints, 1 meshes, 8 vertices, 12 triangles, 16 weights"), std::string::npos) << out;
  EXPECT_NE(out.find("5 frames at 24 fps"), std::string::npos) << out;
  EXPECT_NE(out.find("root motion per pass (8, 0, 0)"), std::string::npos) << out;
}

TEST(InspectCli, BadInputsExitOneWithTheReason) {
  const ChainFiles f = write_chain();
  const std::string dir = test::temp_dir("inspect-bad");
  const std::string bad = dir + "/bad.md5mesh";
  std::ofstream(bad)
      << "MD5Version 10\ncommandline \"\"\nnumJoints 1\nnumMeshes 0\njoints {\n  \"a\" -1 ( 0 0 0 ) 0 0 0 )\n}\n";
  std::string out, err;
  EXPECT_EQ(test::run_command(guff() + " inspect " + bad, &out, &err), 1);
  EXPECT_NE(err.find("bad.md5mesh:6:"), std::string::npos) << err;  // file:line:col
  EXPECT_NE(err.find("expected '('"), std::string::npos) << err;

  EXPECT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim + " --frames 0,5", &out, &err), 1);
  EXPECT_NE(err.find("out of range"), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --frames 1", &out, &err), 1);
  EXPECT_NE(err.find("--frames needs --anim"), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --bogus", &out, &err), 1);
  EXPECT_NE(err.find("unknown option --bogus"), std::string::npos) << err;
  EXPECT_EQ(test::run_command(guff() + " inspect " + dir + "/missing.md5mesh", &out, &err), 1);
  EXPECT_NE(err.find("missing.md5mesh"), std::string::npos) << err;

  // An animation that does not fit the mesh.
  const std::string other = dir + "/other.md5anim";
  std::ofstream(other) << md5::write_anim(test::make_chain_anim(3, 2, 1.0f));
  EXPECT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + other, &out, &err), 1);
  EXPECT_NE(err.find("anim has 3 joints but the mesh has 4"), std::string::npos) << err;
  // Issue 14 item 2: FILE:LINE:COL of the anim's numJoints count (line 5 as the writer lays it out).
  EXPECT_NE(err.find("guff inspect: " + other + ":5:11: does not fit " + f.mesh +
                     ": anim has 3 joints but the mesh has 4"),
            std::string::npos)
      << err;
}

// ---- issue 14: several roots, bounds about the origin, warnings, keyframe w ----------------------

Quat quat(const Value& v) {
  const ListValue& l = v.list_value();
  EXPECT_EQ(l.values_size(), 4);
  if (l.values_size() != 4) return Quat(NAN, NAN, NAN, NAN);
  return Quat(static_cast<float>(l.values(3).number_value()), static_cast<float>(l.values(0).number_value()),
              static_cast<float>(l.values(1).number_value()), static_cast<float>(l.values(2).number_value()));
}

// q v q^-1 in double for any q != 0 (how a consumer reads a reported quaternion).
Vec3 rotate_double(const Quat& qf, const Vec3& vf) {
  const double x = qf.x, y = qf.y, z = qf.z, w = qf.w, vx = vf.x, vy = vf.y, vz = vf.z;
  const double n2 = x * x + y * y + z * z + w * w;
  const double tw = -x * vx - y * vy - z * vz, tx = w * vx + y * vz - z * vy, ty = w * vy + z * vx - x * vz,
               tz = w * vz + x * vy - y * vx;
  return Vec3(static_cast<float>((-tw * x + tx * w - ty * z + tz * y) / n2),
              static_cast<float>((-tw * y + ty * w - tz * x + tx * z) / n2),
              static_cast<float>((-tw * z + tz * w - tx * y + ty * x) / n2));
}

struct TwinFiles {
  std::string mesh, anim;
};
TwinFiles write_twin(const std::string& name, const std::string& mesh_text, const std::string& anim_text) {
  const std::string dir = test::temp_dir(name);
  TwinFiles f{dir + "/twin.md5mesh", dir + "/twin.md5anim"};
  std::ofstream(f.mesh, std::ios::binary) << mesh_text;
  std::ofstream(f.anim, std::ios::binary) << anim_text;
  return f;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(InspectCli, MultiRootRigMatchesTheHandComputation) {
  namespace mr = test::multi_root;
  const TwinFiles f = write_twin("inspect-twin", mr::kMesh, mr::kAnim);
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim + " --json", &out, &err), 0) << err;
  EXPECT_EQ(err, "");  // no warning: the boxes hold the mesh
  const Struct doc = parse_json(out);
  EXPECT_EQ(at(doc, "warnings").list_value().values_size(), 0);
  const ListValue& joints = at(at(doc, "mesh").struct_value(), "joints").list_value();
  ASSERT_EQ(joints.values_size(), mr::kJoints);
  for (int j = 0; j < mr::kJoints; ++j)
    EXPECT_EQ(at(joints.values(j).struct_value(), "parent").number_value(), mr::kParents[size_t(j)]) << j;
  const ListValue& frames = at(at(doc, "anim").struct_value(), "frames").list_value();
  ASSERT_EQ(frames.values_size(), mr::kFrames);
  for (int fr = 0; fr < mr::kFrames; ++fr) {
    const Struct& frame = frames.values(fr).struct_value();
    const ListValue& fj = at(frame, "joints").list_value();
    ASSERT_EQ(fj.values_size(), mr::kJoints);
    for (int j = 0; j < mr::kJoints; ++j)
      EXPECT_NEAR(glm::length(vec3(at(fj.values(j).struct_value(), "position")) -
                              mr::kJointPositions[size_t(fr)][size_t(j)]),
                  0.0f, 1e-4f)
          << "frame " << fr << " joint " << j;
    const ListValue& verts = at(frame, "vertices").list_value().values(0).list_value();
    ASSERT_EQ(verts.values_size(), mr::kVertices);
    for (int v = 0; v < mr::kVertices; ++v)
      EXPECT_NEAR(glm::length(vec3(verts.values(v)) - mr::kVertexPositions[size_t(fr)][size_t(v)]), 0.0f, 1e-4f)
          << "frame " << fr << " vertex " << v;
    // bounds: as the file has them; origin_bounds: minus joint 0's re-based translation (Doom).
    const Struct& b = at(frame, "bounds").struct_value();
    const Struct& ob = at(frame, "origin_bounds").struct_value();
    EXPECT_EQ(vec3(at(ob, "min")), vec3(at(b, "min")) - mr::kRootTranslation[size_t(fr)]) << fr;
    EXPECT_EQ(vec3(at(ob, "max")), vec3(at(b, "max")) - mr::kRootTranslation[size_t(fr)]) << fr;
  }
  EXPECT_EQ(vec3(at(at(frames.values(2).struct_value(), "origin_bounds").struct_value(), "min")), Vec3(-2, 0, 5));

  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim, &out, &err), 0) << err;
  EXPECT_NE(out.find("frame    2 bounds (2, 0, 5) .. (30, 7, 20)  about the origin (-2, 0, 5) .. (26, 7, 20)"),
            std::string::npos)
      << out;
}

TEST(InspectCli, WarningsGoToStderrAndIntoTheJson) {
  namespace mr = test::multi_root;
  // A mesh block beyond numMeshes (line 30) and a degenerate box at frame 2 (line 18).
  const std::string extra = "mesh {\n\tshader \"ignored\"\n\tnumverts 0\n\tnumtris 0\n\tnumweights 0\n}\n";
  const TwinFiles f = write_twin("inspect-warn", mr::kMesh + extra,
                                 replaced(mr::kAnim, "( 2 0 5 ) ( 30 7 20 )", "( 17 0 5 ) ( 17 7 20 )"));
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim, &out, &err), 0) << err;
  EXPECT_NE(err.find("guff inspect: warning: " + f.mesh + ":30:1: mesh block ignored: numMeshes is 1"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("guff inspect: warning: " + f.anim +
                     ":18:2: frame 2: skinned vertex 1 at (2, 0, 20) lies 15 "
                     "units outside the file's bounds"),
            std::string::npos)
      << err;
  EXPECT_NE(out.find("1 meshes"), std::string::npos) << out;  // the ignored block is not counted
  EXPECT_EQ(out.find("warning"), std::string::npos) << out;   // stdout stays the summary

  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim + " --json", &out, &err), 0) << err;
  const Struct doc = parse_json(out);
  const ListValue& w = at(doc, "warnings").list_value();
  ASSERT_EQ(w.values_size(), 2);
  const Struct& w0 = w.values(0).struct_value();
  EXPECT_EQ(at(w0, "file").string_value(), f.mesh);
  EXPECT_EQ(at(w0, "line").number_value(), 30);
  EXPECT_EQ(at(w0, "column").number_value(), 1);
  const Struct& w1 = w.values(1).struct_value();
  EXPECT_EQ(at(w1, "file").string_value(), f.anim);
  EXPECT_EQ(at(w1, "line").number_value(), 18);
  EXPECT_EQ(at(w1, "column").number_value(), 2);
  EXPECT_NE(at(w1, "message").string_value().find("tolerance 0.31"), std::string::npos);
}

// Issue 14 item 5: the vertices printed for a keyframe are the rotation of the joints printed for
// it, also for a stored quaternion with x^2 + y^2 + z^2 above 1 (arm's Qz = -1.01 at keyframe 1).
TEST(InspectCli, KeyframeVerticesAreSkinnedFromTheReportedJoints) {
  namespace mr = test::multi_root;
  const TwinFiles f =
      write_twin("inspect-w", mr::kMesh, replaced(mr::kAnim, "frame 1 {\n\t7 0 6", "frame 1 {\n\t7 -1.01 6"));
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + f.mesh + " --anim " + f.anim + " --frames 1 --json", &out, &err),
            0)
      << err;
  const Struct doc = parse_json(out);
  const Struct& frame = at(at(doc, "anim").struct_value(), "frames").list_value().values(0).struct_value();
  const ListValue& fj = at(frame, "joints").list_value();
  ASSERT_EQ(fj.values_size(), mr::kJoints);
  std::vector<Transform> joints(mr::kJoints);
  for (int j = 0; j < mr::kJoints; ++j)
    joints[size_t(j)] = {vec3(at(fj.values(j).struct_value(), "position")),
                         quat(at(fj.values(j).struct_value(), "orientation"))};
  // Doom's rule on the reported arm: unit, w^2 = |1 - x^2 - y^2 - z^2|, nearly a half turn.
  const Quat& arm = joints[2].rotation;
  EXPECT_NEAR(double(arm.x) * arm.x + double(arm.y) * arm.y + double(arm.z) * arm.z + double(arm.w) * arm.w, 1.0, 1e-6);
  EXPECT_NEAR(double(arm.w) * arm.w,
              std::fabs(1.0 - (double(arm.x) * arm.x + double(arm.y) * arm.y + double(arm.z) * arm.z)), 1e-6);
  EXPECT_NEAR(arm.w, -std::sqrt(0.0201 / 1.0402), 1e-5);
  // The mesh's weights (tests/support/multi_root.h): v0 body (1 0 0), v1 arm (2 0 0), v2 tip (0 1 0),
  // v3 half arm (0 0 1) + half prop (0 0 -1).
  const auto at_joint = [&](int j, Vec3 offset) {
    return joints[size_t(j)].translation + rotate_double(joints[size_t(j)].rotation, offset);
  };
  const Vec3 want[mr::kVertices] = {at_joint(1, Vec3(1, 0, 0)), at_joint(2, Vec3(2, 0, 0)), at_joint(4, Vec3(0, 1, 0)),
                                    0.5f * at_joint(2, Vec3(0, 0, 1)) + 0.5f * at_joint(3, Vec3(0, 0, -1))};
  const ListValue& verts = at(frame, "vertices").list_value().values(0).list_value();
  ASSERT_EQ(verts.values_size(), mr::kVertices);
  for (int v = 0; v < mr::kVertices; ++v)
    EXPECT_NEAR(glm::length(vec3(verts.values(v)) - want[v]), 0.0f, 1e-4f) << "vertex " << v;
  // And the arm's vertex stays 2 units from the arm: a rotation, not a scaled matrix.
  EXPECT_NEAR(glm::length(vec3(verts.values(1)) - joints[2].translation), 2.0f, 1e-5f);
}

TEST(InspectCli, BobJsonHasEveryKeyframeByDefault) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string d = test::md5_data_dir();
  std::string out, err;
  ASSERT_EQ(test::run_command(guff() + " inspect " + d + "/Bob.md5mesh --anim " + d + "/Bob.md5anim --json", &out,
                              &err),
            0)
      << err;
  const Struct doc = parse_json(out);
  const Struct& anim = at(doc, "anim").struct_value();
  EXPECT_EQ(at(anim, "num_frames").number_value(), 140);
  const ListValue& frames = at(anim, "frames").list_value();
  ASSERT_EQ(frames.values_size(), 140);
  const ListValue& verts = at(frames.values(139).struct_value(), "vertices").list_value();
  ASSERT_EQ(verts.values_size(), 6);
  EXPECT_EQ(verts.values(0).list_value().values_size(), 494);
  EXPECT_EQ(at(at(doc, "mesh").struct_value(), "joints").list_value().values_size(), 33);
}

}  // namespace
}  // namespace guff
