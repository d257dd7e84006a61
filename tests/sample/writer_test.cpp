// md5 writer: text Doom accepts (number tokens, quoting) and an exact round trip through our parser.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "guff/md5/md5.h"

namespace guff::md5 {
namespace {

uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

// Bitwise comparisons: EXPECT_EQ on floats would call -0 equal to +0.
void expect_same(const Vec3& a, const Vec3& b, const std::string& what) {
  EXPECT_EQ(bits(a.x), bits(b.x)) << what << " x " << a.x << " vs " << b.x;
  EXPECT_EQ(bits(a.y), bits(b.y)) << what << " y " << a.y << " vs " << b.y;
  EXPECT_EQ(bits(a.z), bits(b.z)) << what << " z " << a.z << " vs " << b.z;
}

void expect_same(const MeshFile& a, const MeshFile& b) {
  EXPECT_EQ(a.commandline, b.commandline);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
    expect_same(a.joints[i].position, b.joints[i].position, "joint position " + std::to_string(i));
    expect_same(a.joints[i].orientation, b.joints[i].orientation, "joint orientation " + std::to_string(i));
  }
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    const MeshPart& pa = a.meshes[m];
    const MeshPart& pb = b.meshes[m];
    EXPECT_EQ(pa.name, pb.name);
    EXPECT_EQ(pa.shader, pb.shader);
    ASSERT_EQ(pa.vertices.size(), pb.vertices.size());
    for (size_t i = 0; i < pa.vertices.size(); ++i) {
      EXPECT_EQ(bits(pa.vertices[i].uv.x), bits(pb.vertices[i].uv.x));
      EXPECT_EQ(bits(pa.vertices[i].uv.y), bits(pb.vertices[i].uv.y));
      EXPECT_EQ(pa.vertices[i].weight_start, pb.vertices[i].weight_start);
      EXPECT_EQ(pa.vertices[i].weight_count, pb.vertices[i].weight_count);
    }
    EXPECT_EQ(pa.triangles, pb.triangles);
    ASSERT_EQ(pa.weights.size(), pb.weights.size());
    for (size_t i = 0; i < pa.weights.size(); ++i) {
      EXPECT_EQ(pa.weights[i].joint, pb.weights[i].joint);
      EXPECT_EQ(bits(pa.weights[i].bias), bits(pb.weights[i].bias));
      expect_same(pa.weights[i].position, pb.weights[i].position, "weight " + std::to_string(i));
    }
  }
}

void expect_same(const AnimFile& a, const AnimFile& b) {
  EXPECT_EQ(a.commandline, b.commandline);
  EXPECT_EQ(a.frame_rate, b.frame_rate);
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_EQ(a.num_animated_components, b.num_animated_components);
  ASSERT_EQ(a.hierarchy.size(), b.hierarchy.size());
  for (size_t i = 0; i < a.hierarchy.size(); ++i) {
    EXPECT_EQ(a.hierarchy[i].name, b.hierarchy[i].name);
    EXPECT_EQ(a.hierarchy[i].parent, b.hierarchy[i].parent);
    EXPECT_EQ(a.hierarchy[i].flags, b.hierarchy[i].flags);
    EXPECT_EQ(a.hierarchy[i].start, b.hierarchy[i].start);
  }
  ASSERT_EQ(a.bounds.size(), b.bounds.size());
  for (size_t i = 0; i < a.bounds.size(); ++i) {
    expect_same(a.bounds[i].min, b.bounds[i].min, "bounds min");
    expect_same(a.bounds[i].max, b.bounds[i].max, "bounds max");
  }
  ASSERT_EQ(a.baseframe.size(), b.baseframe.size());
  for (size_t i = 0; i < a.baseframe.size(); ++i) {
    expect_same(a.baseframe[i].position, b.baseframe[i].position, "baseframe position");
    expect_same(a.baseframe[i].orientation, b.baseframe[i].orientation, "baseframe orientation");
  }
  ASSERT_EQ(a.components.size(), b.components.size());
  for (size_t i = 0; i < a.components.size(); ++i)
    EXPECT_EQ(bits(a.components[i]), bits(b.components[i])) << "component " << i;
}

// Awkward floats: tiny, huge, subnormal, negative zero, values that need 9 digits.
const float kAwkward[] = {0.0f,  -0.0f,       0.5f,        -0.5f,       1.0f / 3.0f,      -2.0f / 3.0f,
                          1e-5f, -1.5e-5f,    1e-30f,      3.0e38f,     -1.17549435e-38f, 1.4e-45f,
                          0.1f,  16777217.0f, 123456.789f, 0.70710677f, -0.99999994f,     1e7f};

MeshFile small_mesh() {
  MeshFile m;
  m.commandline = "mayaexport \"odd\" path\\with\\backslashes";
  m.joints.push_back({"origin", -1, Vec3(0.0f), Vec3(0.0f)});
  m.joints.push_back(
      {"upperarm.L", 0, Vec3(kAwkward[2], kAwkward[3], kAwkward[4]), Vec3(kAwkward[5], kAwkward[6], kAwkward[7])});
  m.joints.push_back(
      {"Bip01 R Hand", 1, Vec3(kAwkward[8], kAwkward[9], kAwkward[10]), Vec3(kAwkward[14], kAwkward[1], kAwkward[16])});
  MeshPart p;
  p.name = "body";
  p.shader = "models/test/skin";
  for (int i = 0; i < 4; ++i) p.vertices.push_back({Vec2(kAwkward[i], kAwkward[17 - i]), i, 1});
  p.triangles = {{0, 1, 2}, {2, 1, 3}};
  for (int i = 0; i < 4; ++i)
    p.weights.push_back({i % 3, kAwkward[(i + 4) % 18], Vec3(kAwkward[i + 8], kAwkward[i + 11], kAwkward[i + 14])});
  m.meshes.push_back(p);
  MeshPart empty;  // Blender exporters write empty meshes; they must survive too
  empty.shader = "";
  m.meshes.push_back(empty);
  return m;
}

AnimFile small_anim() {
  AnimFile a;
  a.commandline = "";
  a.frame_rate = 30;
  a.num_frames = 3;
  a.hierarchy = {{"origin", -1, kTx | kTy | kQz, 0}, {"upperarm.L", 0, 0, 0}, {"Bip01 R Hand", 1, 63, 3}};
  a.num_animated_components = 9;
  for (int f = 0; f < 3; ++f) {
    a.bounds.push_back(Aabb{Vec3(kAwkward[f], kAwkward[f + 3], kAwkward[f + 6]),
                            Vec3(kAwkward[f + 9], kAwkward[f + 12], kAwkward[f + 15])});
    for (int c = 0; c < 9; ++c) a.components.push_back(kAwkward[(f * 9 + c) % 18]);
  }
  for (int j = 0; j < 3; ++j)
    a.baseframe.push_back({Vec3(kAwkward[j], kAwkward[j + 5], kAwkward[j + 10]),
                           Vec3(kAwkward[j + 2], kAwkward[j + 7], kAwkward[j + 12])});
  return a;
}

// Every number token in the text must be something Doom's lexer reads as a number: starts with a
// digit (a '-' before it is its own token), lower-case 'e' only, no inf/nan.
void expect_doom_numbers(const std::string& text) {
  EXPECT_EQ(text.find('E', text.find("numJoints")), std::string::npos) << "upper-case E exponent";
  EXPECT_EQ(text.find("inf"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  for (size_t i = 0; i + 1 < text.size(); ++i) {
    const bool starts_token = i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '-';
    if (starts_token && text[i] == '.') ADD_FAILURE() << "number starting with '.' at " << i;
  }
}

TEST(Md5Writer, MeshRoundTripsBitForBit) {
  const MeshFile m = small_mesh();
  const std::string text = write_mesh(m);
  auto parsed = parse_mesh(text, "small.md5mesh");
  ASSERT_TRUE(parsed.ok()) << parsed.error().to_string() << "\n" << text;
  // Quotes cannot be escaped in MD5 strings; the writer replaces them.
  MeshFile expected = m;
  expected.commandline = "mayaexport 'odd' path\\with\\backslashes";
  expect_same(expected, *parsed);
  // Writing the parsed file again gives the same bytes.
  EXPECT_EQ(write_mesh(*parsed), text);
}

TEST(Md5Writer, AnimRoundTripsBitForBit) {
  const AnimFile a = small_anim();
  const std::string text = write_anim(a);
  auto parsed = parse_anim(text, "small.md5anim");
  ASSERT_TRUE(parsed.ok()) << parsed.error().to_string() << "\n" << text;
  expect_same(a, *parsed);
  EXPECT_EQ(write_anim(*parsed), text);
}

TEST(Md5Writer, NumbersAreDoomTokens) {
  const std::string mesh = write_mesh(small_mesh());
  const std::string anim = write_anim(small_anim());
  expect_doom_numbers(mesh);
  expect_doom_numbers(anim);
  EXPECT_NE(mesh.find("0.5"), std::string::npos);
  EXPECT_NE(mesh.find("-0.5"), std::string::npos);
  EXPECT_NE(mesh.find("1e-05"), std::string::npos) << "shortest form with a lower-case exponent";
}

TEST(Md5Writer, LayoutFollowsTheIdExporter) {
  const std::string text = write_mesh(small_mesh());
  EXPECT_EQ(text.rfind("MD5Version 10\ncommandline \"", 0), 0u);
  EXPECT_NE(text.find("numJoints 3\nnumMeshes 2\n"), std::string::npos);
  EXPECT_NE(text.find("\t\"upperarm.L\"\t0 ( 0.5 -0.5 0.33333334 )"), std::string::npos) << text;
  EXPECT_NE(text.find("\tname \"body\"\n\tshader \"models/test/skin\"\n"), std::string::npos);
  EXPECT_NE(text.find("\tvert 3 ( "), std::string::npos);
  EXPECT_NE(text.find("\ttri 1 2 1 3\n"), std::string::npos);
  EXPECT_NE(text.find("\tweight 0 0 "), std::string::npos);
  // The second mesh has no name: no name line, empty shader.
  EXPECT_NE(text.find("mesh {\n\tshader \"\"\n"), std::string::npos);

  const std::string anim = write_anim(small_anim());
  EXPECT_NE(anim.find("numFrames 3\nnumJoints 3\nframeRate 30\nnumAnimatedComponents 9\n"), std::string::npos);
  EXPECT_NE(anim.find("\t\"Bip01 R Hand\"\t1 63 3\t"), std::string::npos);
  EXPECT_NE(anim.find("frame 2 {\n"), std::string::npos);
}

TEST(Md5Writer, NonFiniteValuesBecomeFiniteNumbers) {
  AnimFile a = small_anim();
  a.bounds[0] = Aabb{};  // empty box: +inf / -inf
  a.components[0] = std::numeric_limits<float>::quiet_NaN();
  const std::string text = write_anim(a);
  expect_doom_numbers(text);
  auto parsed = parse_anim(text, "nonfinite.md5anim");
  ASSERT_TRUE(parsed.ok()) << parsed.error().to_string();
  EXPECT_EQ(parsed->bounds[0].min.x, std::numeric_limits<float>::max());
  EXPECT_EQ(parsed->bounds[0].max.x, -std::numeric_limits<float>::max());
  EXPECT_EQ(parsed->components[0], 0.0f);
}

TEST(Md5Writer, ControlCharactersInNamesCannotBreakTheFile) {
  MeshFile m = small_mesh();
  m.joints[1].name = "bad\nname\"x";
  auto parsed = parse_mesh(write_mesh(m), "names.md5mesh");
  ASSERT_TRUE(parsed.ok()) << parsed.error().to_string();
  EXPECT_EQ(parsed->joints[1].name, "bad name'x");
}

}  // namespace
}  // namespace guff::md5
