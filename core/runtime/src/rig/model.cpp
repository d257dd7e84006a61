#include "guff/rig/model.h"

#include <filesystem>

namespace guff {

Result<Model> build_model(const md5::MeshFile& file, std::string_view file_name) {
  auto skeleton = Skeleton::build(file, file_name);
  if (!skeleton) return skeleton.error();
  auto mesh = Mesh::build(file, **skeleton, file_name);
  if (!mesh) return mesh.error();
  return Model{std::move(*skeleton), std::move(*mesh)};
}

Result<Model> load_model(const std::string& md5mesh_path) {
  auto file = md5::load_mesh(md5mesh_path);
  if (!file) return file.error();
  return build_model(*file, md5mesh_path);
}

Result<std::shared_ptr<const Clip>> load_clip(const std::string& md5anim_path, const Skeleton& skeleton,
                                              std::string name) {
  auto file = md5::load_anim(md5anim_path);
  if (!file) return file.error();
  if (name.empty()) name = std::filesystem::path(md5anim_path).stem().string();
  return Clip::build(*file, skeleton, std::move(name), md5anim_path);
}

}  // namespace guff
