// The sample soldier: assembly (rig -> mesh -> clips) and writing to disk.

#include "fp_strict.h"  // first: see there

#include "guff/sample/soldier.h"

#include <filesystem>
#include <fstream>

#include "guff/base/atomic_file.h"
#include "soldier_internal.h"

namespace guff::sample {

SampleCharacter make_soldier() {
  const detail::Rig rig = detail::build_rig();
  detail::BuiltMesh mesh = detail::build_mesh(rig);
  SampleCharacter out;
  out.clips = detail::build_clips(rig, mesh.file);
  out.mesh = std::move(mesh.file);
  out.bind_positions = std::move(mesh.positions);
  return out;
}

namespace {

// Replaced whole or not at all (guff/base/atomic_file.h).
Result<bool> write_text(const std::string& path, const std::string& text) { return write_file_atomic(path, text); }

}  // namespace

Result<std::vector<std::string>> write_soldier(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{dir, 0, 0, "cannot create directory: " + ec.message()};
  const SampleCharacter soldier = make_soldier();
  std::vector<std::string> paths;
  const std::filesystem::path base(dir);
  paths.push_back((base / "soldier.md5mesh").string());
  if (auto r = write_text(paths.back(), md5::write_mesh(soldier.mesh)); !r) return r.error();
  for (const SampleClip& clip : soldier.clips) {
    paths.push_back((base / (clip.name + ".md5anim")).string());
    if (auto r = write_text(paths.back(), md5::write_anim(clip.anim)); !r) return r.error();
  }
  return paths;
}

}  // namespace guff::sample
