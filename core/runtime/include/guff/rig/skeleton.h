#pragma once
// Skeleton: the immutable joint hierarchy shared by every character of a type.

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/md5/md5.h"

namespace guff {

class Skeleton {
 public:
  // Builds the skeleton from a parsed md5mesh. Fails if there is no joint, if joint 0 is not a
  // root or if a parent does not precede its child.
  //
  // Several roots: any joint whose parent is negative is a root (Doom's md5mesh loader has no
  // single-root rule; Sauerbraten's player model has three). Joint 0 is always a root and is the
  // one the animation system treats specially: its translation is re-based and carries root motion
  // (Clip, playback). Other roots are plain joints placed relative to the model origin.
  static Result<std::shared_ptr<const Skeleton>> build(const md5::MeshFile& mesh, std::string_view file_name = {});

  int num_joints() const { return static_cast<int>(parents_.size()); }
  // parents()[i] == -1 for a root (always for i == 0), else parents()[i] < i.
  std::span<const int> parents() const { return parents_; }
  // The roots in index order: roots()[0] == 0.
  std::span<const int> roots() const { return roots_; }
  std::span<const std::string> names() const { return names_; }
  // The bind pose in model space (as the md5mesh stores it) and parent-relative.
  std::span<const Transform> bind_model() const { return bind_model_; }
  std::span<const Transform> bind_local() const { return bind_local_; }
  // Every joint once, ordered by depth in the hierarchy (the roots first, then their children,
  // then theirs...; file order within a depth, so the first roots().size() entries are roots()).
  // Parents still come before children, and consecutive joints are mostly independent, so a pass
  // in this order keeps several joints in flight where file (depth-first) order makes one long
  // dependency chain.
  std::span<const int> breadth_first_order() const { return breadth_first_; }
  // Index of the joint with this name (case-sensitive), or -1.
  int find(std::string_view name) const;

 private:
  Skeleton() = default;
  std::vector<int> parents_;
  std::vector<int> roots_;
  std::vector<std::string> names_;
  std::vector<Transform> bind_model_;
  std::vector<Transform> bind_local_;
  std::vector<int> breadth_first_;
};

}  // namespace guff
