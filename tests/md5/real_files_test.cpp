// The real files in ../shared/data/md5 (see its README): golden counts, the invalid/ files,
// and parse speed. Skipped when the data directory is absent.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "guff/md5/md5.h"
#include "md5/md5_test_util.h"
#include "support/test_support.h"

namespace guff::md5 {
namespace {

std::string data(const std::string& name) { return guff::test::md5_data_dir() + "/" + name; }

TEST(Md5RealFiles, SimpleCube) {
  GUFF_REQUIRE_MD5_DATA();
  const auto r = load_mesh(data("SimpleCube.md5mesh"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->commandline, "mesh models/code/code.ma -dest models/code/code.md5mesh -game blackrose -game sw");
  ASSERT_EQ(r->joints.size(), 3u);
  EXPECT_EQ(r->joints[0].name, "origin");
  EXPECT_EQ(r->joints[1].name, "root");
  EXPECT_EQ(r->joints[2].name, "joint1");
  EXPECT_EQ(r->joints[0].parent, -1);
  EXPECT_EQ(r->joints[1].parent, 0);
  EXPECT_EQ(r->joints[2].parent, 1);
  EXPECT_EQ(r->joints[2].position, Vec3(0.0249728262f, 0.0000019062f, 31.9803333282f));
  ASSERT_EQ(r->meshes.size(), 1u);
  const MeshPart& p = r->meshes[0];
  EXPECT_EQ(p.shader, "");
  EXPECT_EQ(p.vertices.size(), 24u);
  EXPECT_EQ(p.triangles.size(), 12u);
  EXPECT_EQ(p.weights.size(), 16u);
  for (const MeshVertex& v : p.vertices) EXPECT_EQ(v.weight_count, 2);
  EXPECT_EQ(p.triangles[11], (std::array<int, 3>{22, 20, 23}));
  EXPECT_EQ(p.weights[15].joint, 2);
  EXPECT_EQ(p.weights[15].bias, 0.5f);
  EXPECT_EQ(p.weights[15].position, Vec3(31.9750270844f, 0.0196647644f, -32.0f));
}

TEST(Md5RealFiles, BobMesh) {
  GUFF_REQUIRE_MD5_DATA();
  const auto r = load_mesh(data("Bob.md5mesh"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->commandline, "");
  const char* names[] = {"origin",       "sheath",       "sword",      "pubis",     "pelvis",  "spine",     "neck",
                         "head",         "upperarm.L",   "forearm.L",  "wrist.L",   "thumb.L", "thm_end.L", "fingers.L",
                         "fingerstip.L", "lamp",         "upperarm.R", "forearm.R", "wrist.R", "thumb.R",   "thm_end.R",
                         "fingers.R",    "fingerstip.R", "thigh.R",    "shin.R",    "ankle.R", "toe.R",     "tiptoe.R",
                         "thigh.L",      "shin.L",       "ankle.L",    "toe.L",     "tiptoe.L"};
  ASSERT_EQ(r->joints.size(), 33u);
  for (std::size_t i = 0; i < 33; ++i) {
    EXPECT_EQ(r->joints[i].name, names[i]);
    EXPECT_LT(r->joints[i].parent, static_cast<int>(i));
  }
  EXPECT_EQ(r->joints[0].parent, -1);
  // "( -0.000000 0.016430 -0.006044 )": the one negative zero of the file.
  EXPECT_TRUE(std::signbit(r->joints[0].position.x));
  EXPECT_EQ(r->joints[0].position.y, 0.016430f);

  struct Expect {
    const char* shader;
    std::size_t v, t, w;
    int max_weights;
  };
  const Expect expect[] = {{"guard1_body.png", 494, 628, 867, 4}, {"guard1_face.png", 110, 177, 220, 2},
                           {"guard1_helmet.png", 80, 78, 80, 1},  {"iron_grill.png", 18, 16, 18, 1},
                           {"round_grill.png", 38, 22, 38, 1},    {"guard1_body.png", 135, 106, 135, 1}};
  ASSERT_EQ(r->meshes.size(), 6u);
  std::size_t tv = 0, tt = 0, tw = 0;
  for (std::size_t m = 0; m < 6; ++m) {
    const MeshPart& p = r->meshes[m];
    EXPECT_EQ(p.shader, expect[m].shader) << m;
    EXPECT_EQ(p.vertices.size(), expect[m].v) << m;
    EXPECT_EQ(p.triangles.size(), expect[m].t) << m;
    EXPECT_EQ(p.weights.size(), expect[m].w) << m;
    int max_weights = 0;
    for (const MeshVertex& v : p.vertices) max_weights = std::max(max_weights, v.weight_count);
    EXPECT_EQ(max_weights, expect[m].max_weights) << m;
    // Per-vertex bias sums as the README states them.
    for (const MeshVertex& v : p.vertices) {
      float sum = 0.0f;
      for (int k = 0; k < v.weight_count; ++k) {
        sum += p.weights[static_cast<std::size_t>(v.weight_start + k)].bias;
      }
      EXPECT_NEAR(sum, 1.0f, 2e-6f);
    }
    tv += p.vertices.size();
    tt += p.triangles.size();
    tw += p.weights.size();
  }
  EXPECT_EQ(tv, 875u);
  EXPECT_EQ(tt, 1027u);
  EXPECT_EQ(tw, 1358u);
}

TEST(Md5RealFiles, BobAnim) {
  GUFF_REQUIRE_MD5_DATA();
  const auto r = load_anim(data("Bob.md5anim"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->num_frames, 140);
  EXPECT_EQ(r->frame_rate, 24);
  EXPECT_EQ(r->num_animated_components, 198);
  ASSERT_EQ(r->hierarchy.size(), 33u);
  for (std::size_t i = 0; i < 33; ++i) {
    EXPECT_EQ(r->hierarchy[i].flags, 63);
    EXPECT_EQ(r->hierarchy[i].start, static_cast<int>(6 * i));
  }
  EXPECT_EQ(r->hierarchy[1].name, "sheath");
  EXPECT_EQ(r->bounds.size(), 140u);
  EXPECT_EQ(r->baseframe.size(), 33u);
  EXPECT_EQ(r->components.size(), 140u * 198u);
  // README: the baseframe quaternion of "sheath" is the negation of frame 0's.
  EXPECT_EQ(r->baseframe[1].orientation, Vec3(-0.022398f, 0.133633f, 0.852233f));
  EXPECT_EQ(r->frame(0)[6 + 3], 0.022398f);
  EXPECT_EQ(r->frame(0)[6 + 4], -0.133633f);
  EXPECT_EQ(r->frame(0)[6 + 5], -0.852233f);
  // 2541 "-0.000000" in the file: at least some come out as negative zeros.
  const auto negative_zeros =
      std::count_if(r->components.begin(), r->components.end(), [](float f) { return f == 0.0f && std::signbit(f); });
  EXPECT_GT(negative_zeros, 0);
}

TEST(Md5RealFiles, BobMeshAndAnimAreCompatible) {
  GUFF_REQUIRE_MD5_DATA();
  const auto mesh = load_mesh(data("Bob.md5mesh"));
  const auto anim = load_anim(data("Bob.md5anim"));
  ASSERT_TRUE(mesh.ok() && anim.ok());
  EXPECT_EQ(check_compatible(*mesh, *anim), "");
  const auto cube = load_mesh(data("SimpleCube.md5mesh"));
  ASSERT_TRUE(cube.ok());
  EXPECT_EQ(check_compatible(*cube, *anim), "anim has 33 joints but mesh has 3");
  MeshFile renamed = *mesh;
  renamed.joints[6].name = "neck2";
  EXPECT_EQ(check_compatible(renamed, *anim), "joint 6: anim names it \"neck\" but mesh names it \"neck2\"");
}

TEST(Md5RealFiles, BoarMan) {
  GUFF_REQUIRE_MD5_DATA();
  const auto r = load_mesh(data("BoarMan.md5mesh"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->joints.size(), 1u);
  EXPECT_EQ(r->joints[0].name, "Bone");
  EXPECT_EQ(r->joints[0].orientation, Vec3(-0.707107f, 0.0f, 0.0f));
  ASSERT_EQ(r->meshes.size(), 14u);
  int empty = 0;
  const MeshPart* real = nullptr;
  for (const MeshPart& p : r->meshes) {
    if (p.vertices.empty() && p.triangles.empty() && p.weights.empty()) {
      ++empty;
    } else {
      real = &p;
    }
  }
  EXPECT_EQ(empty, 13);
  ASSERT_NE(real, nullptr);
  EXPECT_EQ(real->vertices.size(), 1552u);
  EXPECT_EQ(real->triangles.size(), 2812u);
  EXPECT_EQ(real->weights.size(), 1552u);
  for (const MeshVertex& v : real->vertices) EXPECT_EQ(v.weight_count, 1);
  for (const MeshWeight& w : real->weights) EXPECT_EQ(w.bias, 1.0f);
}

// Every file in invalid/ is rejected with the file name and a line; the expected place and
// reason for each are in the README table.
TEST(Md5RealFiles, InvalidFilesAreRejected) {
  GUFF_REQUIRE_MD5_DATA();
  struct Case {
    const char* file;
    int line;
    int column;
    const char* fragment;
  };
  const Case cases[] = {
      {"InvalidBoneIndex.md5mesh", 23, 10, "weight 0: joint index 999 is out of range (mesh has 1 joint)"},
      {"OverflowingTriangleIndex.md5mesh", 18, 5, "integer 4294967295 is out of range"},
      {"OverflowingVertexIndex.md5mesh", 15, 6, "integer 4294967295 is out of range"},
      {"OverflowingWeightIndex.md5mesh", 21, 8, "integer 4294967295 is out of range"},
      {"malformed_weight_index.md5mesh", 18, 25,
       "vertex 0: weights 1000000..1000001 are out of range (mesh has 16 weights"},
  };
  for (const Case& c : cases) {
    const std::string path = data(std::string("invalid/") + c.file);
    const auto r = load_mesh(path);
    ASSERT_FALSE(r.ok()) << c.file;
    EXPECT_EQ(r.error().file, path);
    EXPECT_EQ(r.error().line, c.line) << r.error().to_string();
    EXPECT_EQ(r.error().column, c.column) << r.error().to_string();
    EXPECT_NE(r.error().message.find(c.fragment), std::string::npos) << r.error().to_string();
    EXPECT_EQ(r.error().to_string().rfind(path + ":" + std::to_string(c.line) + ":", 0), 0u);
  }
}

// Guff has no md5camera parser: the camera file must be refused by both parsers.
TEST(Md5RealFiles, CameraFileIsNotAMeshOrAnAnim) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string path = data("invalid/InvalidCameraCut.md5camera");
  const auto m = load_mesh(path);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().file, path);
  EXPECT_EQ(m.error().line, 4);
  EXPECT_NE(m.error().message.find("expected 'numJoints' after the commandline, found 'numFrames'"), std::string::npos)
      << m.error().to_string();
  const auto a = load_anim(path);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().line, 5);
  EXPECT_NE(a.error().message.find("expected 'numJoints' after numFrames, found 'frameRate'"), std::string::npos)
      << a.error().to_string();
}

// Every invalid/ file, whatever its kind, is refused by both parsers (none is a valid anim).
TEST(Md5RealFiles, EveryInvalidFileFailsBothParsers) {
  GUFF_REQUIRE_MD5_DATA();
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(data("invalid"))) {
    const std::string path = e.path().string();
    const std::string text = guff::test::read_file(path);
    const auto m = parse_mesh(text, path);
    const auto a = parse_anim(text, path);
    EXPECT_FALSE(m.ok()) << path;
    EXPECT_FALSE(a.ok()) << path;
    if (!m.ok()) {
      EXPECT_GT(m.error().line, 0);
    }
    if (!a.ok()) {
      EXPECT_GT(a.error().line, 0);
    }
    ++files;
  }
  EXPECT_EQ(files, 6);
}

// The fuzz seeds in tests/fuzz/corpus are meant to be valid files (so mutations start from deep
// inside the grammar). Found through this file's own path, which CMake passes in full.
TEST(Md5FuzzSeeds, AllParse) {
  const std::filesystem::path corpus = std::filesystem::path(GUFF_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  if (!std::filesystem::is_directory(corpus)) GTEST_SKIP() << "no " << corpus;
  int files = 0;
  for (const char* kind : {"mesh", "anim"}) {
    for (const auto& e : std::filesystem::directory_iterator(corpus / kind)) {
      const std::string path = e.path().string();
      const std::string text = guff::test::read_file(path);
      if (std::string(kind) == "mesh") {
        const auto r = parse_mesh(text, path);
        EXPECT_TRUE(r.ok()) << r.error().to_string();
      } else {
        const auto r = parse_anim(text, path);
        EXPECT_TRUE(r.ok()) << r.error().to_string();
      }
      ++files;
    }
  }
  EXPECT_GE(files, 4);
}

}  // namespace
}  // namespace guff::md5
