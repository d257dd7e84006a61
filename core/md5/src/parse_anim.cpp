// md5anim version 10, in Doom 3's reading order (md5-format.md section 3), with every index,
// count and component range checked (docs/md5.md lists the checks Doom does not make).

#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include "guff/md5/md5.h"
#include "lexer.h"

namespace guff::md5 {

namespace {

using detail::Reader;

// Smallest number of bytes one item can take in a valid file (see parse_mesh.cpp).
constexpr std::int64_t kMinJointBytes = 7 + 14;  // hierarchy "a 0 0 0" + baseframe "(0 0 0)(0 0 0)"
constexpr std::int64_t kMinFrameBytes = 14 + 8;  // bounds "(0 0 0)(0 0 0)" + "frame 0{" "}"
constexpr std::int64_t kMinComponentBytes = 2;   // a digit and a separator


bool parse_hierarchy(Reader& r, AnimFile& a) {
  const int nj = static_cast<int>(a.hierarchy.size());
  const int nc = a.num_animated_components;
  if (!r.open_block("hierarchy", "'hierarchy' after numAnimatedComponents")) return false;
  for (int i = 0; i < nj; ++i) {
    r.ctx = {"joint", i, nj, -1};
    AnimJoint& j = a.hierarchy[static_cast<std::size_t>(i)];
    detail::Where name_at, parent_at;
    if (!detail::read_joint_name_and_parent(r, i, j.name, j.parent, &name_at, &parent_at)) return false;
    a.hierarchy_at[static_cast<std::size_t>(i)] = {SourcePos{name_at.line, name_at.column},
                                                   SourcePos{parent_at.line, parent_at.column}};
    if (!r.integer(j.flags, "integer component flags after the parent index")) return false;
    if (j.flags < 0 || j.flags > 63) {
      return r.fail_last("joint " + std::to_string(i) + ": flags " + std::to_string(j.flags) + " are not in 0..63");
    }
    if (!r.integer(j.start, "integer first component index after the flags")) return false;
    const int used = std::popcount(static_cast<unsigned>(j.flags));
    if (used > 0) {
      // Doom checks only start < numAnimatedComponents; the joint's components must all fit.
      if (j.start < 0 || std::int64_t{j.start} + used > nc) {
        return r.fail_last("joint " + std::to_string(i) + ": components " + std::to_string(j.start) + ".." +
                           std::to_string(std::int64_t{j.start} + used - 1) + " (flags " + std::to_string(j.flags) +
                           ") are outside the frame's numAnimatedComponents " + std::to_string(nc));
      }
    } else if (nc > 0 && (j.start < 0 || j.start >= nc)) {
      // Unused for flags 0, but Doom range-checks it, so a file Doom refuses is refused here.
      return r.fail_last("joint " + std::to_string(i) + ": first component " + std::to_string(j.start) +
                         " is not in 0.." + std::to_string(nc - 1));
    }
  }
  r.ctx = {};
  return r.close_block("joint of the hierarchy", "numJoints", nj);
}

bool parse_bounds(Reader& r, AnimFile& a) {
  if (!r.open_block("bounds", "'bounds' after the hierarchy")) return false;
  for (int f = 0; f < a.num_frames; ++f) {
    r.ctx = {"bounds", f, a.num_frames, -1};
    Aabb& b = a.bounds[static_cast<std::size_t>(f)];
    const detail::Where at = r.next_at();
    a.bounds_line_at[static_cast<std::size_t>(f)] = SourcePos{at.line, at.column};
    if (!r.vec(b.min, "to open the bounds minimum", "bounds minimum") ||
        !r.vec(b.max, "to open the bounds maximum", "bounds maximum")) {
      return false;
    }
  }
  r.ctx = {};
  return r.close_block("bounds", "numFrames", a.num_frames);
}

bool parse_baseframe(Reader& r, AnimFile& a) {
  const int nj = static_cast<int>(a.baseframe.size());
  if (!r.open_block("baseframe", "'baseframe' after the bounds")) return false;
  for (int i = 0; i < nj; ++i) {
    r.ctx = {"baseframe joint", i, nj, -1};
    BaseJoint& b = a.baseframe[static_cast<std::size_t>(i)];
    if (!r.vec(b.position, "to open the baseframe position", "baseframe position") ||
        !r.vec(b.orientation, "after the baseframe position", "baseframe orientation")) {
      return false;
    }
  }
  r.ctx = {};
  return r.close_block("baseframe joint", "numJoints", nj);
}

bool parse_frames(Reader& r, AnimFile& a) {
  const int nc = a.num_animated_components;
  for (int f = 0; f < a.num_frames; ++f) {
    r.ctx = {"frame", f, a.num_frames, -1};
    if (!r.item_index("frame", "integer frame number after 'frame'", "frame number", f)) return false;
    if (!r.keyword("{", "'{' after the frame number")) return false;
    float* dst = a.components.data() + static_cast<std::size_t>(f) * static_cast<std::size_t>(nc);
    for (int c = 0; c < nc; ++c) {
      if (r.at_punct('}')) {
        return r.fail_expected("frame component " + std::to_string(c) + " (a frame holds " + std::to_string(nc) +
                               " numbers, numAnimatedComponents)");
      }
      if (!r.number(dst[c], "frame component")) return false;
    }
    if (!r.at_punct('}')) {
      return r.fail_expected("'}' after the " + std::to_string(nc) +
                             " components of the frame (numAnimatedComponents)");
    }
    if (!r.keyword("}", "'}'")) return false;
  }
  r.ctx = {};
  // Like Doom, nothing after the last frame is read.
  return true;
}

bool parse_anim_file(Reader& r, AnimFile& a) {
  if (!detail::read_header(r, a.commandline)) return false;
  int nj = 0;
  if (!r.keyed_count(a.num_frames, "numFrames", "after the commandline", "integer frame count after 'numFrames'", 1,
                     kMinFrameBytes) ||
      !r.keyed_count(nj, "numJoints", "after numFrames", "integer joint count after 'numJoints'", 1, kMinJointBytes)) {
    return false;
  }
  a.num_joints_at = SourcePos{r.last().line, r.last().column};
  if (!r.keyword("frameRate", "'frameRate' after numJoints") ||
      !r.integer(a.frame_rate, "integer frame rate after 'frameRate'")) {
    return false;
  }
  if (a.frame_rate <= 0) {
    // Doom accepts 0 and then divides by it.
    return r.fail_last("frameRate " + std::to_string(a.frame_rate) + " must be > 0");
  }
  int& nc = a.num_animated_components;
  if (!r.keyword("numAnimatedComponents", "'numAnimatedComponents' after frameRate") ||
      !r.integer(nc, "integer component count after 'numAnimatedComponents'")) {
    return false;
  }
  if (nc < 0 || nc > 6 * nj) {
    return r.fail_last("numAnimatedComponents " + std::to_string(nc) + " is not in 0.." + std::to_string(6 * nj) +
                       " (6 per joint, numJoints is " + std::to_string(nj) + ")");
  }
  const std::int64_t need =
      std::int64_t{a.num_frames} * (kMinFrameBytes + kMinComponentBytes * nc) + std::int64_t{nj} * kMinJointBytes;
  if (need > static_cast<std::int64_t>(r.remaining())) {
    return r.fail_last("numAnimatedComponents " + std::to_string(nc) + " with numFrames " +
                       std::to_string(a.num_frames) + " and numJoints " + std::to_string(nj) +
                       " is more than the rest of the file can hold");
  }
  a.hierarchy.resize(static_cast<std::size_t>(nj));
  a.hierarchy_at.resize(static_cast<std::size_t>(nj));
  a.bounds.resize(static_cast<std::size_t>(a.num_frames));
  a.bounds_line_at.resize(static_cast<std::size_t>(a.num_frames));
  a.baseframe.resize(static_cast<std::size_t>(nj));
  a.components.resize(static_cast<std::size_t>(a.num_frames) * static_cast<std::size_t>(nc));
  return parse_hierarchy(r, a) && parse_bounds(r, a) && parse_baseframe(r, a) && parse_frames(r, a);
}

}  // namespace

Result<AnimFile> parse_anim(std::string_view text, std::string_view file_name) {
  return detail::parse_file<AnimFile>(text, file_name, /*concatenate_strings=*/false, parse_anim_file);
}

}  // namespace guff::md5
