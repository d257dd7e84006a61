// parse_mesh on small inline files: the grammar, every check Guff adds, and error positions.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "guff/md5/md5.h"
#include "md5/md5_test_util.h"
#include "support/alloc_counter.h"

namespace guff::md5 {
namespace {

using test::replace_once;

// Line numbers below refer to this text.
const std::string kMesh =
    "MD5Version 10\n"                      // 1
    "commandline \"\"\n"                   // 2
    "numJoints 2\n"                        // 3
    "numMeshes 1\n"                        // 4
    "joints {\n"                           // 5
    "\"root\" -1 ( 0 0 0 ) ( 0 0 0 )\n"    // 6
    "\"child\" 0 ( 1 2 3 ) ( 0.5 0 0 )\n"  // 7
    "}\n"                                  // 8
    "mesh {\n"                             // 9
    "shader \"skin\"\n"                    // 10
    "numverts 3\n"                         // 11
    "vert 0 ( 0 0 ) 0 1\n"                 // 12
    "vert 1 ( 1 0 ) 1 1\n"                 // 13
    "vert 2 ( 0 1 ) 2 1\n"                 // 14
    "numtris 1\n"                          // 15
    "tri 0 0 1 2\n"                        // 16
    "numweights 3\n"                       // 17
    "weight 0 0 1 ( 0 0 0 )\n"             // 18
    "weight 1 1 1 ( 1 0 0 )\n"             // 19
    "weight 2 1 0.5 ( 0 1 0 )\n"           // 20
    "}\n";                                 // 21

Result<MeshFile> parse(const std::string& text) { return parse_mesh(text, "t.md5mesh"); }

// parse() under the counting allocator: the largest single allocation it made must stay below
// 1 MiB (the inline test files need a few hundred bytes; a count taken at its word would need GiBs).
constexpr size_t kMaxParseAllocation = size_t{1} << 20;
Result<MeshFile> parse_counted(const std::string& text) {
  ::guff::test::AllocationCounter counter;
  Result<MeshFile> r = parse(text);
  EXPECT_LT(counter.largest(), kMaxParseAllocation) << "the parse allocated " << counter.largest() << " bytes at once";
  return r;
}

TEST(Md5MeshParse, ValidFile) {
  const auto r = parse(kMesh);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const MeshFile& m = *r;
  EXPECT_EQ(m.commandline, "");
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.joints[0].name, "root");
  EXPECT_EQ(m.joints[0].parent, -1);
  EXPECT_EQ(m.joints[1].name, "child");
  EXPECT_EQ(m.joints[1].parent, 0);
  EXPECT_EQ(m.joints[1].position, Vec3(1, 2, 3));
  EXPECT_EQ(m.joints[1].orientation, Vec3(0.5f, 0, 0));
  ASSERT_EQ(m.meshes.size(), 1u);
  const MeshPart& p = m.meshes[0];
  EXPECT_EQ(p.name, "");
  EXPECT_EQ(p.shader, "skin");
  ASSERT_EQ(p.vertices.size(), 3u);
  EXPECT_EQ(p.vertices[1].uv, Vec2(1, 0));
  EXPECT_EQ(p.vertices[2].weight_start, 2);
  EXPECT_EQ(p.vertices[2].weight_count, 1);
  ASSERT_EQ(p.triangles.size(), 1u);
  EXPECT_EQ(p.triangles[0], (std::array<int, 3>{0, 1, 2}));
  ASSERT_EQ(p.weights.size(), 3u);
  EXPECT_EQ(p.weights[2].joint, 1);
  EXPECT_EQ(p.weights[2].bias, 0.5f);
  EXPECT_EQ(p.weights[2].position, Vec3(0, 1, 0));
}

TEST(Md5MeshParse, ErrorToStringFormat) {
  const auto r = parse(replace_once(kMesh, "\"child\" 0 ( 1 2 3 )", "\"child\" 0 1 2 3 )"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().file, "t.md5mesh");
  EXPECT_EQ(r.error().to_string(),
            "t.md5mesh:7:11: expected '(' after joint parent index, found number '1' (joint 1 of 2)");
}

TEST(Md5MeshParse, OptionalNameLine) {
  const auto r = parse(replace_once(kMesh, "mesh {\n", "mesh {\nname \"body\"\n"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->meshes[0].name, "body");
  EXPECT_EQ(r->meshes[0].shader, "skin");
}

TEST(Md5MeshParse, ZeroMeshesAndEmptyMeshes) {
  auto r = parse(kMesh.substr(0, kMesh.find("mesh {")));
  EXPECT_FALSE(r.ok());  // numMeshes 1 but no block
  const std::string none = replace_once(kMesh.substr(0, kMesh.find("mesh {")), "numMeshes 1", "numMeshes 0");
  r = parse(none);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(r->meshes.empty());
  r = parse(none + "mesh { shader \"\" numverts 0 numtris 0 numweights 0 }");
  ASSERT_TRUE(r.ok());  // trailing text after the last mesh is never read
  r = parse(replace_once(none, "numMeshes 0", "numMeshes 1") +
            "mesh { shader \"\" numverts 0 numtris 0 numweights 0 }");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(r->meshes[0].vertices.empty());
}

TEST(Md5MeshParse, VersionMustBe10) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "MD5Version 10", "MD5Version 11")), 1, 12,
                        "MD5Version 11 is not supported");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "MD5Version", "MD5version")), 1, 1,
                        "expected 'MD5Version' at the start of the file, found 'MD5version'");
}

TEST(Md5MeshParse, CommandlineIsMandatory) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "commandline \"\"\n", "")), 2, 1,
                        "expected 'commandline' after the version, found 'numJoints'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "commandline \"\"", "commandline 5")), 2, 13,
                        "expected commandline string after 'commandline'");
}

TEST(Md5MeshParse, IntegerFieldRejectsFloat) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numverts 3", "numverts 3.0")), 11, 10,
                        "expected integer vertex count after 'numverts', found number '3.0'");
}

TEST(Md5MeshParse, IntegerOverflowIsAnError) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "tri 0 0 1 2", "tri 0 0 1 4294967296")), 16, 11,
                        "integer 4294967296 is out of range");
}

TEST(Md5MeshParse, JointParentChecks) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "\"child\" 0", "\"child\" 1")), 7, 9,
                        "parent 1 of joint 1 must be an earlier joint (0..0)");
  // Several roots (issue 14): any negative parent makes a root, as in Doom's md5mesh loader. This
  // was an error ("only joint 0 may be a root"); now the file parses with both joints as roots.
  const auto two_roots = parse(replace_once(kMesh, "\"child\" 0", "\"child\" -3"));
  ASSERT_TRUE(two_roots.ok()) << two_roots.error().to_string();
  EXPECT_EQ(two_roots->joints[0].parent, -1);
  EXPECT_EQ(two_roots->joints[1].parent, -1);
  EXPECT_EQ(two_roots->joints[1].name, "child");
  EXPECT_TRUE(two_roots->warnings.empty());
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "\"root\" -1", "\"root\" 0")), 6, 8, "joint 0 must be the root");
  // Any negative parent is a root and is stored as -1.
  const auto r = parse(replace_once(kMesh, "\"root\" -1", "\"root\" -7"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->joints[0].parent, -1);
}

TEST(Md5MeshParse, NumJointsMustBePositive) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numJoints 2", "numJoints 0")), 3, 11,
                        "numJoints 0 is not allowed (must be >= 1)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numMeshes 1", "numMeshes -1")), 4, 11, "numMeshes -1 is negative");
}

TEST(Md5MeshParse, JointCountMustMatchLines) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numJoints 2", "numJoints 1")), 7, 1,
                        "expected '}' after the last joint (numJoints is 1), found string \"child\"");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numJoints 2", "numJoints 3")), 8, 1,
                        "expected joint name, found '}' (joint 2 of 3)");
}

TEST(Md5MeshParse, PerLineIndexMustEqualPosition) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "vert 1 (", "vert 7 (")), 13, 6,
                        "vert index 7 must equal its position 1");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "tri 0 0", "tri 1 0")), 16, 5,
                        "tri index 1 must equal its position 0");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "weight 2 1", "weight 3 1")), 20, 8,
                        "weight index 3 must equal its position 2");
}

TEST(Md5MeshParse, VertexNeedsAWeight) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "vert 2 ( 0 1 ) 2 1", "vert 2 ( 0 1 ) 2 0")), 14, 18,
                        "vertex 2 has weight count 0");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "vert 2 ( 0 1 ) 2 1", "vert 2 ( 0 1 ) -1 1")), 14, 16,
                        "vertex 2: first weight index -1 is negative");
}

TEST(Md5MeshParse, WeightRangeMustFit) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "vert 2 ( 0 1 ) 2 1", "vert 2 ( 0 1 ) 2 2")), 14, 16,
                        "vertex 2: weights 2..3 are out of range (mesh has 3 weights");
}

TEST(Md5MeshParse, TriangleIndicesInRange) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "tri 0 0 1 2", "tri 0 0 1 3")), 16, 11,
                        "triangle 0: vertex index 3 is out of range (mesh has 3 vertices)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "tri 0 0 1 2", "tri 0 -1 1 2")), 16, 7,
                        "triangle 0: vertex index -1 is out of range");
}

TEST(Md5MeshParse, WeightJointInRange) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "weight 2 1 0.5", "weight 2 999 0.5")), 20, 10,
                        "weight 2: joint index 999 is out of range (mesh has 2 joints)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "weight 2 1 0.5", "weight 2 1 0.5 (")), 20, 18,
                        "expected number in weight position, found '(' (weight 2 of 3, mesh 0)");
}

TEST(Md5MeshParse, ItemCountsMustMatchLines) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numverts 3", "numverts 2")), 14, 1,
                        "expected 'numtris' after the last vert (numverts is 2), found 'vert'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numweights 3", "numweights 2")), 20, 1,
                        "expected '}' after the last weight (numweights is 2), found 'weight'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numtris 1", "numtris 2")), 17, 1,
                        "expected 'tri', found 'numweights' (tri 1 of 2, mesh 0)");
}

// The counts claim billions of elements: the parser must reject them before reserving storage for
// them, so no single allocation of the parse comes near what the counts would need.
TEST(Md5MeshParse, HugeCountsFailBeforeAllocating) {
  {  // Control: the counter sees the parse's allocations (so a small largest() means something).
    ::guff::test::AllocationCounter counter;
    const auto ok = parse(kMesh);
    ASSERT_TRUE(ok.ok()) << ok.error().to_string();
    EXPECT_GT(counter.count(), 0u);
    EXPECT_GT(counter.largest(), 0u);
  }
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numverts 3", "numverts 2000000000")), 11, 10,
                        "numverts 2000000000 is more than the rest of the file can hold");
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numtris 1", "numtris 1000000000")), 15, 9,
                        "numtris 1000000000 is more than the rest of the file can hold");
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numweights 3", "numweights 2147483647")), 17, 12,
                        "numweights 2147483647 is more than the rest of the file can hold");
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numJoints 2", "numJoints 1000000000")), 3, 11,
                        "numJoints 1000000000 is more than the rest of the file can hold");
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numMeshes 1", "numMeshes 100000")), 4, 11,
                        "numMeshes 100000 is more than the rest of the file can hold");
  // A count that the rest of the file can just hold passes this check and fails on content.
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kMesh, "numverts 3", "numverts 4")), 15, 1,
                        "expected 'vert', found 'numtris' (vert 3 of 4, mesh 0)");
}

TEST(Md5MeshParse, FloatsOutOfRangeAndNonNumbers) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "weight 2 1 0.5", "weight 2 1 1e39")), 20, 12,
                        "number 1e39 is out of the float range");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1 -1e39 3 )")), 7, 15,
                        "number -1e39 is out of the float range");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1 1.#INF 3 )")), 7, 15,
                        "float exceptions such as 1.#INF");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1 nan 3 )")), 7, 15,
                        "expected number in joint position, found 'nan'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1 inf 3 )")), 7, 15, "found 'inf'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1 +2 3 )")), 7, 15,
                        "expected number in joint position, found '+'");
}

TEST(Md5MeshParse, UpperCaseExponentIsRejected) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 1.5E-05 2 3 )")), 7, 16,
                        "expected number in joint position, found 'E'");
  const auto r = parse(replace_once(kMesh, "( 1 2 3 )", "( 1.5e-05 2 3 )"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->joints[1].position.x, 1.5e-05f);
}

TEST(Md5MeshParse, NegativeZeroAndSeparateMinus) {
  const auto r = parse(replace_once(kMesh, "( 1 2 3 )", "( -0 - 5 -0.000000 )"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const Vec3 p = r->joints[1].position;
  EXPECT_EQ(p.x, 0.0f);
  EXPECT_TRUE(std::signbit(p.x));
  EXPECT_EQ(p.y, -5.0f);
  EXPECT_TRUE(std::signbit(p.z));
  EXPECT_FALSE(std::signbit(r->joints[0].position.x));
}

TEST(Md5MeshParse, OctalHexAndSuffixes) {
  const auto r =
      parse(replace_once(replace_once(kMesh, "( 1 2 3 )", "( 010 0x10 1.5f )"), "numverts 3", "numverts 03"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->joints[1].position, Vec3(8, 16, 1.5f));
  // "08" is the two numbers 0 and 8: one number too many inside the vector.
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "( 1 2 3 )", "( 08 2 3 )")), 7, 18,
                        "expected ')' after the 3 numbers of joint position, found number '3'");
}

TEST(Md5MeshParse, StringsAndKeywords) {
  // md5mesh concatenates adjacent quoted strings.
  auto r = parse(replace_once(kMesh, "\"child\"", "\"ch\" /* c */ \"ild\""));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->joints[1].name, "child");
  // Bare names work for joint names and shaders; quoted keywords match as in Doom.
  r = parse(replace_once(replace_once(kMesh, "\"child\"", "upperarm.L"), "vert 0", "\"vert\" 0"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->joints[1].name, "upperarm.L");
  // Bytes >= 0x80 are kept inside quotes.
  r = parse(replace_once(kMesh, "\"child\"", "\"ch\xC3\xA9\""));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->joints[1].name, "ch\xC3\xA9");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "\"child\"", "\"child")), 7, 1, "newline inside a quoted string");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "\"child\"", "12")), 7, 1,
                        "expected joint name, found number '12' (joint 1 of 2)");
}

TEST(Md5MeshParse, EndOfFileMessages) {
  const std::string cut = kMesh.substr(0, kMesh.find("( 0 1 ) 2 1"));
  GUFF_EXPECT_MD5_ERROR(parse(cut), 14, 8, "unexpected end of file, expected '(' before the texture coordinates");
  GUFF_EXPECT_MD5_ERROR(parse(cut + "/* open comment"), 14, 23,
                        "unexpected end of file inside an unterminated /* comment");
  GUFF_EXPECT_MD5_ERROR(parse(""), 1, 1, "unexpected end of file, expected 'MD5Version'");
}

TEST(Md5MeshParse, EmbeddedNulEndsTheFile) {
  std::string text = kMesh;
  text[text.find("numtris")] = '\0';
  GUFF_EXPECT_MD5_ERROR(parse(text), 15, 1, "unexpected end of file at a NUL byte");
  const auto r = parse(kMesh + std::string("\0garbage\"", 9));
  EXPECT_TRUE(r.ok());
}

TEST(Md5MeshParse, TrailingTextIsNotRead) {
  const auto r = parse(kMesh + "\"unterminated garbage\n");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->warnings.empty());  // not a mesh block: nothing to warn about
}

// Issue 14 item 4: Doom reads numMeshes blocks and nothing after them; Guff does the same and
// warns at the first block it ignores (Hell Knight variants: numMeshes 1 with 2 or 4 blocks).
TEST(Md5MeshParse, MeshBlocksBeyondNumMeshesAreIgnoredWithAWarning) {
  const std::string block =
      "mesh {\n"            // 22
      "shader \"extra\"\n"  // 23
      "numverts 0\nnumtris 0\nnumweights 0\n"
      "}\n";
  const auto r = parse(kMesh + block + "  " + block);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->meshes.size(), 1u);
  EXPECT_EQ(r->meshes[0].shader, "skin");
  ASSERT_EQ(r->warnings.size(), 1u);  // the first ignored block only
  const Warning& w = r->warnings[0];
  EXPECT_EQ(w.file, "t.md5mesh");
  EXPECT_EQ(w.line, 22);
  EXPECT_EQ(w.column, 1);
  EXPECT_EQ(w.to_string(),
            "t.md5mesh:22:1: mesh block ignored: numMeshes is 1, and Doom reads that many blocks and nothing after "
            "them (neither does Guff)");
  // The ignored block is not parsed: a broken one is no error (Doom never reads it either).
  const auto broken = parse(kMesh + "\n\n   mesh { shader 5 garbage");
  ASSERT_TRUE(broken.ok()) << broken.error().to_string();
  ASSERT_EQ(broken->warnings.size(), 1u);
  EXPECT_EQ(broken->warnings[0].line, 24);
  EXPECT_EQ(broken->warnings[0].column, 4);
  // numMeshes 0 with one block: the block is ignored too.
  const auto none = parse(replace_once(kMesh, "numMeshes 1", "numMeshes 0"));
  ASSERT_TRUE(none.ok()) << none.error().to_string();
  EXPECT_TRUE(none->meshes.empty());
  ASSERT_EQ(none->warnings.size(), 1u);
  EXPECT_EQ(none->warnings[0].line, 9);
  EXPECT_NE(none->warnings[0].message.find("numMeshes is 0"), std::string::npos);
}

TEST(Md5MeshParse, CommentGluedTokenIsRejected) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kMesh, "numtris 1", "/* x */numtris 1")), 15, 8,
                        "a token directly after '*/'");
}

TEST(Md5MeshParse, Utf8ByteOrderMarkIsWhitespace) {
  const auto r = parse("\xEF\xBB\xBF" + kMesh);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(test::same_mesh(*r, *parse(kMesh)));
}

TEST(Md5MeshParse, LayoutIsFree) {
  const std::string odd =
      "MD5Version 10 commandline \"a\" numJoints 1 numMeshes 1 joints { root -1 (0 0 0)(0 0 0) }"
      " mesh { shader s numverts 1 vert 0 (0 0)0 1 numtris 0 numweights 1 weight 0 0 1 (0 0 0) }";
  const auto r = parse(odd);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->joints[0].name, "root");
  EXPECT_EQ(r->meshes[0].shader, "s");
}

}  // namespace
}  // namespace guff::md5
