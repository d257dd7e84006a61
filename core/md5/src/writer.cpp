// MD5 version 10 writer: the layout of id's Maya exporter (tabs, one record per line), with every
// float printed in its shortest round-trip form so that parse(write(x)) == x bit for bit.
//
// What Doom's tokenizer needs from the text (../shared/reference/md5-format.md section 1):
// * numbers start with a digit, a sign is a separate '-' token, exponents use a lower-case 'e';
//   std::to_chars gives exactly that ("0.5", "-0.5", "1e-05"), never ".5" or "E";
// * inf and nan are not numbers at all, so they are replaced (see write_float);
// * quoted strings have no escapes and end at a newline, so '"' and control bytes inside names
//   cannot be represented and are replaced by '\'' and ' '.

#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "guff/md5/md5.h"

namespace guff::md5 {
namespace {

class TextOut {
 public:
  explicit TextOut(size_t reserve) { s_.reserve(reserve); }

  TextOut& raw(std::string_view text) {
    s_.append(text);
    return *this;
  }

  TextOut& integer(long long v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s_.append(buf, r.ptr);
    return *this;
  }

  // Shortest text that reads back as the same float. Non-finite values cannot be written in MD5:
  // nan becomes 0 and +-inf the largest finite float of that sign (an empty Aabb's min/max).
  TextOut& number(float v) {
    if (std::isnan(v)) v = 0.0f;
    if (std::isinf(v)) v = std::copysign(std::numeric_limits<float>::max(), v);
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s_.append(buf, r.ptr);
    return *this;
  }

  // Text inside a // comment: a control byte (a newline above all) would end the comment early.
  TextOut& comment(std::string_view text) {
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      s_.push_back(u < 0x20 || u == 0x7f ? ' ' : c);
    }
    return *this;
  }

  TextOut& quoted(std::string_view text) {
    s_.push_back('"');
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"') {
        s_.push_back('\'');
      } else if (u < 0x20 || u == 0x7f) {
        s_.push_back(' ');
      } else {
        s_.push_back(c);
      }
    }
    s_.push_back('"');
    return *this;
  }

  TextOut& vec(const Vec2& v) {
    raw("( ").number(v.x).raw(" ").number(v.y).raw(" )");
    return *this;
  }

  TextOut& vec(const Vec3& v) {
    raw("( ").number(v.x).raw(" ").number(v.y).raw(" ").number(v.z).raw(" )");
    return *this;
  }

  std::string take() { return std::move(s_); }

 private:
  std::string s_;
};

void header(TextOut& out, const std::string& commandline) {
  out.raw("MD5Version 10\ncommandline ").quoted(commandline).raw("\n\n");
}

}  // namespace

std::string write_mesh(const MeshFile& mesh) {
  size_t estimate = 256 + mesh.joints.size() * 96;
  for (const MeshPart& part : mesh.meshes)
    estimate += 128 + part.vertices.size() * 48 + part.triangles.size() * 32 + part.weights.size() * 72;
  TextOut out(estimate);
  header(out, mesh.commandline);
  out.raw("numJoints ").integer(static_cast<long long>(mesh.joints.size())).raw("\n");
  out.raw("numMeshes ").integer(static_cast<long long>(mesh.meshes.size())).raw("\n\n");

  out.raw("joints {\n");
  for (const MeshJoint& j : mesh.joints) {
    out.raw("\t").quoted(j.name).raw("\t").integer(j.parent).raw(" ");
    out.vec(j.position).raw(" ").vec(j.orientation);
    // id's exporter names the parent in a trailing comment; it helps people reading the file.
    const bool has_parent = j.parent >= 0 && static_cast<size_t>(j.parent) < mesh.joints.size();
    out.raw("\t\t// ");
    if (has_parent) out.comment(mesh.joints[static_cast<size_t>(j.parent)].name);
    out.raw("\n");
  }
  out.raw("}\n");

  for (const MeshPart& part : mesh.meshes) {
    out.raw("\nmesh {\n");
    // Doom reads an optional "name" token before the shader; write it only when there is one so
    // that a file without it round-trips to an empty name.
    if (!part.name.empty()) out.raw("\tname ").quoted(part.name).raw("\n");
    out.raw("\tshader ").quoted(part.shader).raw("\n\n");

    out.raw("\tnumverts ").integer(static_cast<long long>(part.vertices.size())).raw("\n");
    for (size_t i = 0; i < part.vertices.size(); ++i) {
      const MeshVertex& v = part.vertices[i];
      out.raw("\tvert ").integer(static_cast<long long>(i)).raw(" ").vec(v.uv).raw(" ");
      out.integer(v.weight_start).raw(" ").integer(v.weight_count).raw("\n");
    }

    out.raw("\n\tnumtris ").integer(static_cast<long long>(part.triangles.size())).raw("\n");
    for (size_t i = 0; i < part.triangles.size(); ++i) {
      const auto& t = part.triangles[i];
      out.raw("\ttri ").integer(static_cast<long long>(i)).raw(" ").integer(t[0]).raw(" ");
      out.integer(t[1]).raw(" ").integer(t[2]).raw("\n");
    }

    out.raw("\n\tnumweights ").integer(static_cast<long long>(part.weights.size())).raw("\n");
    for (size_t i = 0; i < part.weights.size(); ++i) {
      const MeshWeight& w = part.weights[i];
      out.raw("\tweight ").integer(static_cast<long long>(i)).raw(" ").integer(w.joint).raw(" ");
      out.number(w.bias).raw(" ").vec(w.position).raw("\n");
    }
    out.raw("}\n");
  }
  return out.take();
}

std::string write_anim(const AnimFile& anim) {
  const size_t num_joints = anim.hierarchy.size();
  const size_t num_frames = anim.num_frames > 0 ? static_cast<size_t>(anim.num_frames) : 0;
  const size_t per_frame = anim.num_animated_components > 0 ? static_cast<size_t>(anim.num_animated_components) : 0;
  TextOut out(512 + num_joints * 128 + num_frames * (64 + per_frame * 12));
  header(out, anim.commandline);
  out.raw("numFrames ").integer(anim.num_frames).raw("\n");
  out.raw("numJoints ").integer(static_cast<long long>(num_joints)).raw("\n");
  out.raw("frameRate ").integer(anim.frame_rate).raw("\n");
  out.raw("numAnimatedComponents ").integer(anim.num_animated_components).raw("\n\n");

  out.raw("hierarchy {\n");
  for (const AnimJoint& j : anim.hierarchy) {
    out.raw("\t").quoted(j.name).raw("\t").integer(j.parent).raw(" ").integer(j.flags).raw(" ");
    out.integer(j.start).raw("\t// ");
    if (j.parent >= 0 && static_cast<size_t>(j.parent) < num_joints)
      out.comment(anim.hierarchy[static_cast<size_t>(j.parent)].name);
    if (j.flags != 0) {
      // The flagged components spelled out, as id's exporter does ("( Tx Ty Qz )").
      static constexpr const char* kNames[6] = {"Tx", "Ty", "Tz", "Qx", "Qy", "Qz"};
      out.raw(" (");
      for (int b = 0; b < 6; ++b)
        if ((j.flags >> b) & 1) out.raw(" ").raw(kNames[b]);
      out.raw(" )");
    }
    out.raw("\n");
  }
  out.raw("}\n\n");

  // The struct is raw data; a short vector is written padded (empty box / identity pose / 0) so
  // that the text is always well-formed for the counts it declares.
  out.raw("bounds {\n");
  for (size_t f = 0; f < num_frames; ++f) {
    const Aabb box = f < anim.bounds.size() ? anim.bounds[f] : Aabb{Vec3(0.0f), Vec3(0.0f)};
    out.raw("\t").vec(box.min).raw(" ").vec(box.max).raw("\n");
  }
  out.raw("}\n\n");

  out.raw("baseframe {\n");
  for (size_t j = 0; j < num_joints; ++j) {
    const BaseJoint b = j < anim.baseframe.size() ? anim.baseframe[j] : BaseJoint{};
    out.raw("\t").vec(b.position).raw(" ").vec(b.orientation).raw("\n");
  }
  out.raw("}\n\n");

  // One line per animated joint inside each frame (id layout): a new line starts at each flagged
  // joint's first component. Components not covered by any joint still get written, in order.
  std::vector<char> line_start(per_frame, 0);
  for (const AnimJoint& j : anim.hierarchy)
    if (j.flags != 0 && j.start >= 0 && static_cast<size_t>(j.start) < per_frame)
      line_start[static_cast<size_t>(j.start)] = 1;
  for (size_t f = 0; f < num_frames; ++f) {
    out.raw("frame ").integer(static_cast<long long>(f)).raw(" {\n");
    const size_t base = f * per_frame;
    for (size_t c = 0; c < per_frame; ++c) {
      if (c == 0) {
        out.raw("\t");
      } else if (line_start[c]) {
        out.raw("\n\t");
      } else {
        out.raw(" ");
      }
      out.number(base + c < anim.components.size() ? anim.components[base + c] : 0.0f);
    }
    if (per_frame > 0) out.raw("\n");
    out.raw("}\n\n");
  }
  return out.take();
}

}  // namespace guff::md5
