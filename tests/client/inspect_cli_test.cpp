// `guff inspect` through the real binary: the summary, the guff.inspect.v1 JSON, and errors.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "guff/jobs/jobs.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"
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
