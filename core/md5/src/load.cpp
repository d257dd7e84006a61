// File loading for MD5 files and the mesh/anim compatibility check.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "guff/md5/md5.h"

namespace guff::md5 {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// Reads the whole file as bytes. On failure returns false with a message for the Error.
bool read_whole_file(const std::string& path, std::string& out, std::string& problem) {
  errno = 0;
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) {
    problem = std::string("cannot open file: ") + std::strerror(errno);
    return false;
  }
  out.clear();
  char buf[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buf, 1, sizeof buf, f.get());
    out.append(buf, n);
    if (n < sizeof buf) break;
  }
  if (std::ferror(f.get())) {
    // A directory opens fine on Linux and fails here with EISDIR.
    problem = std::string("cannot read file: ") + std::strerror(errno);
    return false;
  }
  return true;
}

Error file_error(const std::string& path, std::string message) {
  Error e;
  e.file = path;
  e.message = std::move(message);
  return e;
}

}  // namespace

Result<MeshFile> load_mesh(const std::string& path) {
  std::string text, problem;
  if (!read_whole_file(path, text, problem)) return file_error(path, std::move(problem));
  return parse_mesh(text, path);
}

Result<AnimFile> load_anim(const std::string& path) {
  std::string text, problem;
  if (!read_whole_file(path, text, problem)) return file_error(path, std::move(problem));
  return parse_anim(text, path);
}

std::string check_compatible(const MeshFile& mesh, const AnimFile& anim) {
  const std::size_t na = anim.hierarchy.size();
  const std::size_t nm = mesh.joints.size();
  if (na != nm) {
    return "anim has " + std::to_string(na) + " joints but mesh has " + std::to_string(nm);
  }
  for (std::size_t i = 0; i < na; ++i) {
    const AnimJoint& a = anim.hierarchy[i];
    const MeshJoint& m = mesh.joints[i];
    // Case-sensitive on purpose: Doom looks joints up case-insensitively, but a case
    // difference between two exports of one rig is a mistake worth reporting.
    if (a.name != m.name) {
      return "joint " + std::to_string(i) + ": anim names it \"" + a.name + "\" but mesh names it \"" + m.name + "\"";
    }
    const int pa = a.parent < 0 ? -1 : a.parent;
    const int pm = m.parent < 0 ? -1 : m.parent;
    if (pa != pm) {
      return "joint " + std::to_string(i) + " (\"" + a.name + "\"): anim parent is " + std::to_string(pa) +
             " but mesh parent is " + std::to_string(pm);
    }
  }
  return std::string();
}

}  // namespace guff::md5
