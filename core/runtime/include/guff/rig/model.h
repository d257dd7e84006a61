#pragma once
// Model: a skeleton and its skinned mesh, built from one md5mesh; plus file-loading shortcuts.

#include <memory>
#include <string>

#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"

namespace guff {

struct Model {
  std::shared_ptr<const Skeleton> skeleton;
  std::shared_ptr<const Mesh> mesh;
};

Result<Model> build_model(const md5::MeshFile& file, std::string_view file_name = {});
// Parses and builds; errors carry the path.
Result<Model> load_model(const std::string& md5mesh_path);
// Parses an md5anim and builds it against the skeleton; the clip is named after the file's stem
// unless a name is given.
Result<std::shared_ptr<const Clip>> load_clip(const std::string& md5anim_path, const Skeleton& skeleton,
                                              std::string name = {});

}  // namespace guff
