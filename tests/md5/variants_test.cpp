// Generated variants of the real files: layouts Doom accepts must give exactly the same structs
// (bit for bit), and truncated files must fail cleanly.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "guff/md5/md5.h"
#include "md5/md5_test_util.h"
#include "support/test_support.h"

namespace guff::md5 {
namespace {

using test::replace_all;
using test::replace_separators;
using test::strip_line_comments;

std::string data(const std::string& name) { return guff::test::md5_data_dir() + "/" + name; }

struct Variant {
  const char* name;
  std::string (*make)(const std::string&);
};

// Each rewrite keeps the token sequence of the original.
const Variant kVariants[] = {
    {"crlf", [](const std::string& t) { return replace_all(t, "\n", "\r\n"); }},
    {"one line", [](const std::string& t) { return replace_separators(strip_line_comments(t), " "); }},
    {"block comment between every token",
     [](const std::string& t) { return replace_separators(strip_line_comments(t), " /* x */ "); }},
    {"block comments spanning lines",
     [](const std::string& t) { return replace_separators(strip_line_comments(t), " ", " /* a\n b */\n"); }},
    {"line comment after every line", [](const std::string& t) { return replace_all(t, "\n", " // c\n"); }},
    {"tabs", [](const std::string& t) { return replace_separators(strip_line_comments(t), "\t", "\n\t"); }},
    {"control bytes and UTF-8 between tokens",
     [](const std::string& t) {
       return replace_separators(strip_line_comments(t), "\x01\xC3\xA9\x1f", "\r\n\x0b\x0c");
     }},
    {"minimal separators",
     [](const std::string& t) {
       // Punctuation needs no space around it.
       std::string s = replace_separators(strip_line_comments(t), " ");
       s = replace_all(s, " ( ", "(");
       s = replace_all(s, " ) ", ")");
       s = replace_all(s, " { ", "{");
       s = replace_all(s, " } ", "}");
       return s;
     }},
};

void check_mesh_variants(const std::string& file) {
  const std::string text = guff::test::read_file(data(file));
  const auto base = parse_mesh(text, file);
  ASSERT_TRUE(base.ok()) << base.error().to_string();
  for (const Variant& v : kVariants) {
    const std::string changed = v.make(text);
    ASSERT_NE(changed, text) << v.name;
    const auto r = parse_mesh(changed, file);
    ASSERT_TRUE(r.ok()) << file << " / " << v.name << ": " << r.error().to_string();
    EXPECT_TRUE(test::same_mesh(*base, *r)) << file << " / " << v.name;
  }
}

void check_anim_variants(const std::string& file) {
  const std::string text = guff::test::read_file(data(file));
  const auto base = parse_anim(text, file);
  ASSERT_TRUE(base.ok()) << base.error().to_string();
  for (const Variant& v : kVariants) {
    const std::string changed = v.make(text);
    const auto r = parse_anim(changed, file);
    ASSERT_TRUE(r.ok()) << file << " / " << v.name << ": " << r.error().to_string();
    EXPECT_TRUE(test::same_anim(*base, *r)) << file << " / " << v.name;
  }
}

TEST(Md5Variants, SimpleCube) {
  GUFF_REQUIRE_MD5_DATA();
  check_mesh_variants("SimpleCube.md5mesh");
}
TEST(Md5Variants, BobMesh) {
  GUFF_REQUIRE_MD5_DATA();
  check_mesh_variants("Bob.md5mesh");
}
TEST(Md5Variants, BoarMan) {
  GUFF_REQUIRE_MD5_DATA();
  check_mesh_variants("BoarMan.md5mesh");
}
TEST(Md5Variants, BobAnim) {
  GUFF_REQUIRE_MD5_DATA();
  check_anim_variants("Bob.md5anim");
}

TEST(Md5Variants, ErrorLinesFollowTheLayout) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string text = guff::test::read_file(data("invalid/InvalidBoneIndex.md5mesh"));
  const auto lf = parse_mesh(text, "x");
  const auto crlf = parse_mesh(replace_all(text, "\n", "\r\n"), "x");
  const auto one = parse_mesh(replace_separators(strip_line_comments(text), " "), "x");
  ASSERT_FALSE(lf.ok());
  ASSERT_FALSE(crlf.ok());
  ASSERT_FALSE(one.ok());
  EXPECT_EQ(crlf.error().line, lf.error().line);
  EXPECT_EQ(crlf.error().column, lf.error().column);
  EXPECT_EQ(crlf.error().message, lf.error().message);
  EXPECT_EQ(one.error().line, 1);
  EXPECT_EQ(one.error().message, lf.error().message);
}

// Joint names may be split into adjacent quoted strings in md5mesh (Doom concatenates them),
// not in md5anim.
TEST(Md5Variants, SplitStringsOnlyInMesh) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string mesh = guff::test::read_file(data("Bob.md5mesh"));
  const auto base = parse_mesh(mesh, "m");
  const auto split = parse_mesh(replace_all(mesh, "\"upperarm.L\"", "\"upper\" \"arm\" /**/ \".L\""), "m");
  ASSERT_TRUE(base.ok());
  ASSERT_TRUE(split.ok()) << split.error().to_string();
  EXPECT_TRUE(test::same_mesh(*base, *split));
  const std::string anim = guff::test::read_file(data("Bob.md5anim"));
  const auto a = parse_anim(replace_all(anim, "\"upperarm.L\"", "\"upper\" \"arm.L\""), "a");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("expected integer parent index"), std::string::npos);
}

// Cutting a file anywhere before the end of its last token is an error (never a crash, never
// an allocation beyond the text); cutting after it parses to the same structs.
template <typename Parse, typename Same>
void check_truncations(const std::string& text, std::size_t step, Parse parse, Same same) {
  const auto full = parse(text);
  ASSERT_TRUE(full.ok());
  const std::size_t last = text.rfind('}');  // the last token either grammar reads
  ASSERT_NE(last, std::string::npos);
  std::vector<std::size_t> cuts;
  for (std::size_t n = 0; n < text.size(); n += step) cuts.push_back(n);
  cuts.insert(cuts.end(), {last, last + 1, text.size()});
  int errors = 0;
  for (const std::size_t n : cuts) {
    const auto r = parse(std::string_view(text).substr(0, n));
    if (n <= last) {
      ASSERT_FALSE(r.ok()) << "cut at " << n << " parsed";
      ASSERT_GE(r.error().line, 1) << n;
      ASSERT_GE(r.error().column, 1) << n;
      ++errors;
    } else {
      ASSERT_TRUE(r.ok()) << "cut at " << n << ": " << r.error().to_string();
      ASSERT_TRUE(same(*full, *r)) << n;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(Md5Variants, TruncatedSimpleCubeAtEveryByte) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string text = guff::test::read_file(data("SimpleCube.md5mesh"));
  check_truncations(
      text, 1, [](std::string_view t) { return parse_mesh(t, "cube"); }, test::same_mesh);
}

TEST(Md5Variants, TruncatedBobMeshEvery37Bytes) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string text = guff::test::read_file(data("Bob.md5mesh"));
  check_truncations(
      text, 37, [](std::string_view t) { return parse_mesh(t, "bob"); }, test::same_mesh);
}

TEST(Md5Variants, TruncatedBobAnimEvery997Bytes) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string text = guff::test::read_file(data("Bob.md5anim"));
  check_truncations(
      text, 997, [](std::string_view t) { return parse_anim(t, "bob"); }, test::same_anim);
}

TEST(Md5Variants, TruncatedOneLineAnimEndsWithEndOfFileMessages) {
  GUFF_REQUIRE_MD5_DATA();
  const std::string text = replace_separators(strip_line_comments(guff::test::read_file(data("Bob.md5anim"))), " ");
  // Cuts at token boundaries (just before a space) end in "unexpected end of file" once the
  // cut is far enough from the header that the counts still fit in the text that is left.
  int checked = 0;
  for (std::size_t n = text.find(' ', text.size() / 2); n != std::string::npos && n + 1 < text.rfind('}');
       n = text.find(' ', n + 1001)) {
    const auto r = parse_anim(text.substr(0, n), "bob");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().line, 1);
    EXPECT_EQ(r.error().column, static_cast<int>(n) + 1);
    EXPECT_NE(r.error().message.find("unexpected end of file, expected"), std::string::npos) << r.error().to_string();
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

}  // namespace
}  // namespace guff::md5
