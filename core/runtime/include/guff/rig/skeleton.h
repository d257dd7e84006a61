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
  // Builds the skeleton from a parsed md5mesh. Fails if there is no joint, if a parent does not
  // precede its child, or if joint 0 is not the single root.
  static Result<std::shared_ptr<const Skeleton>> build(const md5::MeshFile& mesh, std::string_view file_name = {});

  int num_joints() const { return static_cast<int>(parents_.size()); }
  // parents()[i] < i for i > 0; parents()[0] == -1.
  std::span<const int> parents() const { return parents_; }
  std::span<const std::string> names() const { return names_; }
  // The bind pose in model space (as the md5mesh stores it) and parent-relative.
  std::span<const Transform> bind_model() const { return bind_model_; }
  std::span<const Transform> bind_local() const { return bind_local_; }
  // Every joint once, ordered by depth in the hierarchy (root first, then its children, then
  // theirs...; file order within a depth). Parents still come before children, and consecutive
  // joints are mostly independent, so a pass in this order keeps several joints in flight where
  // file (depth-first) order makes one long dependency chain.
  std::span<const int> breadth_first_order() const { return breadth_first_; }
  // Index of the joint with this name (case-sensitive), or -1.
  int find(std::string_view name) const;

 private:
  Skeleton() = default;
  std::vector<int> parents_;
  std::vector<std::string> names_;
  std::vector<Transform> bind_model_;
  std::vector<Transform> bind_local_;
  std::vector<int> breadth_first_;
};

}  // namespace guff
