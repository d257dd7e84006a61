#pragma once
// Helpers for the md5 tests: exact struct comparison (floats bit for bit, so -0 != +0) and text
// rewrites that keep the token sequence of an MD5 file.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <string_view>

#include "guff/md5/md5.h"

namespace guff::md5::test {

inline std::uint32_t bits(float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

inline bool same(float a, float b) { return bits(a) == bits(b); }
template <typename V>
bool same_vec(const V& a, const V& b) {
  for (typename V::length_type i = 0; i < V::length(); ++i) {
    if (!same(a[i], b[i])) return false;
  }
  return true;
}

inline ::testing::AssertionResult same_mesh(const MeshFile& a, const MeshFile& b) {
  auto fail = [](const std::string& what) { return ::testing::AssertionFailure() << what; };
  if (a.commandline != b.commandline) return fail("commandline differs");
  if (a.joints.size() != b.joints.size()) return fail("joint count differs");
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    const auto &x = a.joints[i], &y = b.joints[i];
    if (x.name != y.name || x.parent != y.parent || !same_vec(x.position, y.position) ||
        !same_vec(x.orientation, y.orientation)) {
      return fail("joint " + std::to_string(i) + " differs");
    }
  }
  if (a.meshes.size() != b.meshes.size()) return fail("mesh count differs");
  for (std::size_t m = 0; m < a.meshes.size(); ++m) {
    const MeshPart &p = a.meshes[m], &q = b.meshes[m];
    const std::string at = "mesh " + std::to_string(m) + ": ";
    if (p.name != q.name || p.shader != q.shader) return fail(at + "name/shader differ");
    if (p.vertices.size() != q.vertices.size() || p.triangles.size() != q.triangles.size() ||
        p.weights.size() != q.weights.size()) {
      return fail(at + "counts differ");
    }
    for (std::size_t i = 0; i < p.vertices.size(); ++i) {
      const auto &x = p.vertices[i], &y = q.vertices[i];
      if (!same_vec(x.uv, y.uv) || x.weight_start != y.weight_start || x.weight_count != y.weight_count) {
        return fail(at + "vertex " + std::to_string(i) + " differs");
      }
    }
    if (p.triangles != q.triangles) return fail(at + "triangles differ");
    for (std::size_t i = 0; i < p.weights.size(); ++i) {
      const auto &x = p.weights[i], &y = q.weights[i];
      if (x.joint != y.joint || !same(x.bias, y.bias) || !same_vec(x.position, y.position)) {
        return fail(at + "weight " + std::to_string(i) + " differs");
      }
    }
  }
  return ::testing::AssertionSuccess();
}

inline ::testing::AssertionResult same_anim(const AnimFile& a, const AnimFile& b) {
  auto fail = [](const std::string& what) { return ::testing::AssertionFailure() << what; };
  if (a.commandline != b.commandline) return fail("commandline differs");
  if (a.frame_rate != b.frame_rate || a.num_frames != b.num_frames ||
      a.num_animated_components != b.num_animated_components) {
    return fail("header differs");
  }
  if (a.hierarchy.size() != b.hierarchy.size()) return fail("joint count differs");
  for (std::size_t i = 0; i < a.hierarchy.size(); ++i) {
    const auto &x = a.hierarchy[i], &y = b.hierarchy[i];
    if (x.name != y.name || x.parent != y.parent || x.flags != y.flags || x.start != y.start) {
      return fail("hierarchy joint " + std::to_string(i) + " differs");
    }
  }
  if (a.bounds.size() != b.bounds.size()) return fail("bounds count differs");
  for (std::size_t i = 0; i < a.bounds.size(); ++i) {
    if (!same_vec(a.bounds[i].min, b.bounds[i].min) || !same_vec(a.bounds[i].max, b.bounds[i].max))
      return fail("bounds " + std::to_string(i) + " differ");
  }
  if (a.baseframe.size() != b.baseframe.size()) return fail("baseframe count differs");
  for (std::size_t i = 0; i < a.baseframe.size(); ++i) {
    if (!same_vec(a.baseframe[i].position, b.baseframe[i].position) ||
        !same_vec(a.baseframe[i].orientation, b.baseframe[i].orientation))
      return fail("baseframe " + std::to_string(i) + " differs");
  }
  if (a.components.size() != b.components.size()) return fail("component count differs");
  for (std::size_t i = 0; i < a.components.size(); ++i) {
    if (!same(a.components[i], b.components[i])) return fail("component " + std::to_string(i) + " differs");
  }
  return ::testing::AssertionSuccess();
}

// Removes `//` comments (outside quoted strings), keeping the line breaks.
inline std::string strip_line_comments(std::string_view text) {
  std::string out;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') in_string = !in_string;
    if (c == '\n') in_string = false;
    if (!in_string && c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
      while (i < text.size() && text[i] != '\n') ++i;
      if (i < text.size()) out += '\n';
      continue;
    }
    out += c;
  }
  return out;
}

// Replaces each run of whitespace outside quoted strings by `sep` (`\n` runs by `nl_sep` when it
// is given). Text must have no comments (see strip_line_comments).
inline std::string replace_separators(std::string_view text, std::string_view sep, const char* nl_sep = nullptr) {
  std::string out;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"') in_string = !in_string;
    const auto u = static_cast<unsigned char>(c);
    if (!in_string && u <= 0x20) {
      bool newline = false;
      while (i < text.size() && static_cast<unsigned char>(text[i]) <= 0x20) {
        newline = newline || text[i] == '\n';
        ++i;
      }
      out += (newline && nl_sep != nullptr) ? std::string_view(nl_sep) : sep;
      continue;
    }
    out += c;
    ++i;
  }
  return out;
}

// Replaces every occurrence of `from` by `to`.
inline std::string replace_all(std::string text, std::string_view from, std::string_view to) {
  std::size_t pos = 0;
  while ((pos = text.find(from, pos)) != std::string::npos) {
    text.replace(pos, from.size(), to);
    pos += to.size();
  }
  return text;
}

// Replaces the first occurrence of `from` (which must exist) by `to`.
inline std::string replace_once(std::string text, std::string_view from, std::string_view to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

}  // namespace guff::md5::test

// Asserts that `result` failed at line:col with a message containing `fragment`.
#define GUFF_EXPECT_MD5_ERROR(result, line_, col_, fragment)                             \
  do {                                                                                   \
    const auto& r_ = (result);                                                           \
    ASSERT_FALSE(r_.ok()) << "parsed but should have failed";                            \
    EXPECT_EQ(r_.error().line, (line_)) << r_.error().to_string();                       \
    EXPECT_EQ(r_.error().column, (col_)) << r_.error().to_string();                      \
    EXPECT_NE(r_.error().message.find(fragment), std::string::npos)                      \
        << "message: " << r_.error().message << "\nexpected to contain: " << (fragment); \
  } while (0)
