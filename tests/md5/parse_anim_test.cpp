// parse_anim on small inline files, check_compatible and load_* error handling.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "guff/md5/md5.h"
#include "md5/md5_test_util.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace guff::md5 {
namespace {

using test::replace_once;

// Line numbers below refer to this text. root animates Tx Ty (flags 3) from component 0,
// child Qx Qz (flags 40) from component 2.
const std::string kAnim =
    "MD5Version 10\n"            // 1
    "commandline \"x\"\n"        // 2
    "numFrames 2\n"              // 3
    "numJoints 2\n"              // 4
    "frameRate 24\n"             // 5
    "numAnimatedComponents 4\n"  // 6
    "hierarchy {\n"              // 7
    "\"root\" -1 3 0\n"          // 8
    "\"child\" 0 40 2\n"         // 9
    "}\n"                        // 10
    "bounds {\n"                 // 11
    "( -1 -1 -1 ) ( 1 1 1 )\n"   // 12
    "( -2 -2 -2 ) ( 2 2 2 )\n"   // 13
    "}\n"                        // 14
    "baseframe {\n"              // 15
    "( 0 0 0 ) ( 0 0 0 )\n"      // 16
    "( 1 0 0 ) ( 0 0.5 0 )\n"    // 17
    "}\n"                        // 18
    "frame 0 {\n"                // 19
    "1 2 3 4\n"                  // 20
    "}\n"                        // 21
    "frame 1 {\n"                // 22
    "5 6 7 8\n"                  // 23
    "}\n";                       // 24

Result<AnimFile> parse(const std::string& text) { return parse_anim(text, "t.md5anim"); }

// parse() under the counting allocator: the largest single allocation it made must stay below
// 1 MiB (the inline test files need a few hundred bytes; a count taken at its word would need GiBs).
constexpr size_t kMaxParseAllocation = size_t{1} << 20;
Result<AnimFile> parse_counted(const std::string& text) {
  ::guff::test::AllocationCounter counter;
  Result<AnimFile> r = parse(text);
  EXPECT_LT(counter.largest(), kMaxParseAllocation) << "the parse allocated " << counter.largest() << " bytes at once";
  return r;
}

TEST(Md5AnimParse, ValidFile) {
  const auto r = parse(kAnim);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const AnimFile& a = *r;
  EXPECT_EQ(a.commandline, "x");
  EXPECT_EQ(a.num_frames, 2);
  EXPECT_EQ(a.frame_rate, 24);
  EXPECT_EQ(a.num_animated_components, 4);
  ASSERT_EQ(a.hierarchy.size(), 2u);
  EXPECT_EQ(a.hierarchy[0].name, "root");
  EXPECT_EQ(a.hierarchy[0].parent, -1);
  EXPECT_EQ(a.hierarchy[0].flags, kTx | kTy);
  EXPECT_EQ(a.hierarchy[1].flags, kQx | kQz);
  EXPECT_EQ(a.hierarchy[1].start, 2);
  ASSERT_EQ(a.bounds.size(), 2u);
  EXPECT_EQ(a.bounds[1].min, Vec3(-2));
  EXPECT_EQ(a.bounds[1].max, Vec3(2));
  ASSERT_EQ(a.baseframe.size(), 2u);
  EXPECT_EQ(a.baseframe[1].position, Vec3(1, 0, 0));
  EXPECT_EQ(a.baseframe[1].orientation, Vec3(0, 0.5f, 0));
  ASSERT_EQ(a.components.size(), 8u);
  EXPECT_EQ(a.frame(1)[0], 5.0f);
  EXPECT_EQ(a.frame(1)[3], 8.0f);
}

TEST(Md5AnimParse, FrameNumberMustEqualIndex) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "frame 1 {", "frame 3 {")), 22, 7,
                        "frame number 3 must equal its position 1 (frame 1 of 2)");
}

TEST(Md5AnimParse, MissingFrame) {
  const std::string cut = kAnim.substr(0, kAnim.find("frame 1"));
  GUFF_EXPECT_MD5_ERROR(parse(cut), 22, 1, "unexpected end of file, expected 'frame' (frame 1 of 2)");
  GUFF_EXPECT_MD5_ERROR(parse(cut + "bounds"), 22, 1, "expected 'frame', found 'bounds' (frame 1 of 2)");
}

TEST(Md5AnimParse, FrameHoldsExactlyNumAnimatedComponents) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "5 6 7 8", "5 6 7")), 24, 1,
                        "expected frame component 3 (a frame holds 4 numbers");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "5 6 7 8", "5 6 7 8 9")), 23, 9,
                        "expected '}' after the 4 components of the frame");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "5 6 7 8", "5 6 x 8")), 23, 5,
                        "expected frame component, found 'x' (frame 1 of 2)");
}

TEST(Md5AnimParse, HeaderChecks) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "commandline \"x\"\n", "")), 2, 1,
                        "expected 'commandline' after the version");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "numFrames 2", "numFrames 0")), 3, 11,
                        "numFrames 0 is not allowed (must be >= 1)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "numJoints 2", "numJoints 0")), 4, 11, "numJoints 0 is not allowed");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "frameRate 24", "frameRate 0")), 5, 11, "frameRate 0 must be > 0");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "frameRate 24", "frameRate -3")), 5, 11, "frameRate -3 must be > 0");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "frameRate 24", "frameRate 24.0")), 5, 11,
                        "expected integer frame rate after 'frameRate', found number '24.0'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "numAnimatedComponents 4", "numAnimatedComponents 13")), 6, 23,
                        "numAnimatedComponents 13 is not in 0..12");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "numAnimatedComponents 4", "numAnimatedComponents -1")), 6, 23,
                        "numAnimatedComponents -1 is not in 0..12");
}

TEST(Md5AnimParse, SectionOrderIsFixed) {
  std::string swapped = kAnim;
  const std::string bounds = "bounds {\n( -1 -1 -1 ) ( 1 1 1 )\n( -2 -2 -2 ) ( 2 2 2 )\n}\n";
  const std::string base = "baseframe {\n( 0 0 0 ) ( 0 0 0 )\n( 1 0 0 ) ( 0 0.5 0 )\n}\n";
  swapped = replace_once(swapped, bounds, "@B@");
  swapped = replace_once(swapped, base, bounds);
  swapped = replace_once(swapped, "@B@", base);
  GUFF_EXPECT_MD5_ERROR(parse(swapped), 11, 1, "expected 'bounds' after the hierarchy, found 'baseframe'");
}

TEST(Md5AnimParse, HierarchyParents) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0", "\"child\" 1")), 9, 9,
                        "parent 1 of joint 1 must be an earlier joint");
  // Several roots (issue 14): accepted as in md5mesh (Doom's md5anim loader refuses them with
  // "Animations may have only one root joint", so no multi-root mesh could be animated there;
  // Guff follows the mesh loader and Sauerbraten). This was an error ("only joint 0 may be a root").
  const auto two_roots = parse(replace_once(kAnim, "\"child\" 0", "\"child\" -1"));
  ASSERT_TRUE(two_roots.ok()) << two_roots.error().to_string();
  EXPECT_EQ(two_roots->hierarchy[1].parent, -1);
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"root\" -1", "\"root\" 0")), 8, 8, "joint 0 must be the root");
  const auto r = parse(replace_once(kAnim, "\"root\" -1", "\"root\" -2"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->hierarchy[0].parent, -1);
}

// Issue 14 item 2: the parser keeps where numJoints and each hierarchy line are, for mesh/anim
// mismatch errors (Clip::build, tests/rig/multi_root_test.cpp).
TEST(Md5AnimParse, KeepsThePositionsOfNumJointsAndTheHierarchyLines) {
  const auto r = parse(replace_once(kAnim, "\"child\" 0", "  \"child\"   0"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->num_joints_at.line, 4);
  EXPECT_EQ(r->num_joints_at.column, 11);
  ASSERT_EQ(r->hierarchy_at.size(), 2u);
  EXPECT_EQ(r->hierarchy_at[0].name.line, 8);
  EXPECT_EQ(r->hierarchy_at[0].name.column, 1);
  EXPECT_EQ(r->hierarchy_at[0].parent.line, 8);
  EXPECT_EQ(r->hierarchy_at[0].parent.column, 8);  // the '-' of -1
  EXPECT_EQ(r->hierarchy_at[1].name.line, 9);
  EXPECT_EQ(r->hierarchy_at[1].name.column, 3);
  EXPECT_EQ(r->hierarchy_at[1].parent.column, 13);
}

TEST(Md5AnimParse, FlagsAndComponentRanges) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 64 2")), 9, 11,
                        "joint 1: flags 64 are not in 0..63");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 -1 2")), 9, 11,
                        "flags -1 are not in 0..63");
  // start + popcount(flags) must fit: Doom only checks start < numAnimatedComponents.
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 40 3")), 9, 14,
                        "joint 1: components 3..4 (flags 40) are outside the frame's "
                        "numAnimatedComponents 4");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 40 -1")), 9, 14, "components -1..0");
  // Flags 0: start unused but still within Doom's check.
  auto r = parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 0 3"));
  EXPECT_TRUE(r.ok());
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\" 0 40 2", "\"child\" 0 0 4")), 9, 13,
                        "joint 1: first component 4 is not in 0..3");
}

TEST(Md5AnimParse, NoAnimatedComponents) {
  std::string text = replace_once(kAnim, "numAnimatedComponents 4", "numAnimatedComponents 0");
  text = replace_once(text, "\"root\" -1 3 0", "\"root\" -1 0 -7");  // n == 0: Doom checks nothing
  text = replace_once(text, "\"child\" 0 40 2", "\"child\" 0 0 99");
  text = replace_once(text, "1 2 3 4\n", "");
  text = replace_once(text, "5 6 7 8\n", "");
  const auto r = parse(text);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(r->components.empty());
  EXPECT_EQ(r->hierarchy[0].start, -7);
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(text, "\"child\" 0 0 99", "\"child\" 0 1 0")), 9, 13,
                        "components 0..0 (flags 1) are outside");
}

TEST(Md5AnimParse, NoStringConcatenation) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "\"child\"", "\"ch\" \"ild\"")), 9, 6,
                        "expected integer parent index after the joint name, found string \"ild\"");
}

// The counts claim billions of elements: the parser must reject them before reserving storage for
// them, so no single allocation of the parse comes near what the counts would need.
TEST(Md5AnimParse, HugeCountsFailBeforeAllocating) {
  {  // Control: the counter sees the parse's allocations (so a small largest() means something).
    ::guff::test::AllocationCounter counter;
    const auto ok = parse(kAnim);
    ASSERT_TRUE(ok.ok()) << ok.error().to_string();
    EXPECT_GT(counter.count(), 0u);
    EXPECT_GT(counter.largest(), 0u);
  }
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kAnim, "numFrames 2", "numFrames 2000000000")), 3, 11,
                        "numFrames 2000000000 is more than the rest of the file can hold");
  GUFF_EXPECT_MD5_ERROR(parse_counted(replace_once(kAnim, "numJoints 2", "numJoints 100000000")), 4, 11,
                        "numJoints 100000000 is more than the rest of the file can hold");
  // Each count alone is plausible; frames x components is not.
  std::string text = replace_once(kAnim, "numFrames 2", "numFrames 10");
  text = replace_once(text, "numJoints 2", "numJoints 9");
  text = replace_once(text, "numAnimatedComponents 4", "numAnimatedComponents 54");
  GUFF_EXPECT_MD5_ERROR(parse_counted(text), 6, 23,
                        "numAnimatedComponents 54 with numFrames 10 and numJoints 9 is more than "
                        "the rest of the file can hold");
}

TEST(Md5AnimParse, BoundsAndBaseframeCounts) {
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "( -2 -2 -2 ) ( 2 2 2 )\n", "")), 13, 1,
                        "expected '(' to open the bounds minimum, found '}' (bounds 1 of 2)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "( 1 0 0 ) ( 0 0.5 0 )\n",
                                           "( 1 0 0 ) ( 0 0.5 0 )\n( 1 0 0 ) ( 0 0.5 0 )\n")),
                        18, 1, "expected '}' after the last baseframe joint (numJoints is 2)");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "( 1 0 0 ) ( 0 0.5 0 )", "( 1 0 0 ) ( 0 0.5 )")), 17, 19,
                        "expected number in baseframe orientation, found ')'");
}

TEST(Md5AnimParse, NumbersInFrames) {
  const auto r = parse(replace_once(kAnim, "5 6 7 8", "-0 -.5 1e-3 1.5f"));
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(std::signbit(r->frame(1)[0]));
  EXPECT_EQ(r->frame(1)[1], -0.5f);
  EXPECT_EQ(r->frame(1)[2], 1e-3f);
  EXPECT_EQ(r->frame(1)[3], 1.5f);
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "5 6 7 8", "5 6 7 1E3")), 23, 8,
                        "expected '}' after the 4 components of the frame (numAnimatedComponents), found 'E3'");
  GUFF_EXPECT_MD5_ERROR(parse(replace_once(kAnim, "5 6 7 8", "5 6 7 1e39")), 23, 7,
                        "number 1e39 is out of the float range");
}

TEST(Md5AnimParse, TrailingTextIsNotRead) { EXPECT_TRUE(parse(kAnim + "frame 2 { garbage \"\n").ok()); }

// ---- check_compatible --------------------------------------------------------------------------

MeshFile mesh_with(std::initializer_list<std::pair<const char*, int>> joints) {
  MeshFile m;
  for (const auto& [name, parent] : joints) m.joints.push_back(MeshJoint{name, parent, {}, {}});
  return m;
}
AnimFile anim_with(std::initializer_list<std::pair<const char*, int>> joints) {
  AnimFile a;
  for (const auto& [name, parent] : joints) a.hierarchy.push_back(AnimJoint{name, parent, 0, 0});
  return a;
}

TEST(Md5Compatible, MatchingHierarchies) {
  EXPECT_EQ(check_compatible(mesh_with({{"a", -1}, {"b", 0}}), anim_with({{"a", -1}, {"b", 0}})), "");
}

TEST(Md5Compatible, JointCount) {
  EXPECT_EQ(check_compatible(mesh_with({{"a", -1}, {"b", 0}}), anim_with({{"a", -1}})),
            "anim has 1 joints but mesh has 2");
}

TEST(Md5Compatible, NamesInOrderCaseSensitive) {
  EXPECT_EQ(check_compatible(mesh_with({{"a", -1}, {"neck", 0}}), anim_with({{"a", -1}, {"neck2", 0}})),
            "joint 1: anim names it \"neck2\" but mesh names it \"neck\"");
  EXPECT_NE(check_compatible(mesh_with({{"a", -1}, {"Neck", 0}}), anim_with({{"a", -1}, {"neck", 0}})), "");
  EXPECT_NE(check_compatible(mesh_with({{"a", -1}, {"b", 0}}), anim_with({{"b", -1}, {"a", 0}})), "");
}

TEST(Md5Compatible, Parents) {
  EXPECT_EQ(check_compatible(mesh_with({{"a", -1}, {"b", 0}, {"c", 1}}), anim_with({{"a", -1}, {"b", 0}, {"c", 0}})),
            "joint 2 (\"c\"): anim parent is 0 but mesh parent is 1");
}

// ---- load_mesh / load_anim --------------------------------------------------------------------

TEST(Md5Load, MissingFileIsAnError) {
  const auto r = load_mesh("/nonexistent/dir/x.md5mesh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().file, "/nonexistent/dir/x.md5mesh");
  EXPECT_EQ(r.error().line, 0);
  EXPECT_NE(r.error().message.find("cannot open file"), std::string::npos);
  EXPECT_NE(r.error().message.find("No such file"), std::string::npos);
  const auto a = load_anim("/nonexistent/dir/x.md5anim");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().line, 0);
}

TEST(Md5Load, DirectoryIsAnError) {
  const std::string dir = guff::test::temp_dir("md5load");
  const auto r = load_anim(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().file, dir);
  EXPECT_EQ(r.error().line, 0);
}

TEST(Md5Load, ReadsBinaryAndNamesTheFile) {
  const std::string path = guff::test::temp_dir("md5load") + "/crlf.md5anim";
  {
    std::ofstream out(path, std::ios::binary);
    out << test::replace_all(kAnim, "\n", "\r\n");
  }
  const auto r = load_anim(path);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(test::same_anim(*r, *parse(kAnim)));
  {
    std::ofstream out(path, std::ios::binary);
    out << replace_once(kAnim, "frame 1 {", "frame 3 {");
  }
  const auto bad = load_anim(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string().rfind(path + ":22:7: ", 0), 0u) << bad.error().to_string();
}

}  // namespace
}  // namespace guff::md5
