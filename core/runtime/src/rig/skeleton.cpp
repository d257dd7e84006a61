#include "guff/rig/skeleton.h"

#include <algorithm>

namespace guff {

Result<std::shared_ptr<const Skeleton>> Skeleton::build(const md5::MeshFile& mesh, std::string_view file_name) {
  const auto fail = [&](std::string message) { return Error{std::string(file_name), 0, 0, std::move(message)}; };
  const size_t n = mesh.joints.size();
  if (n == 0) return fail("model has no joints");
  if (mesh.joints[0].parent >= 0) return fail("joint 0 (\"" + mesh.joints[0].name + "\") must be the root");
  std::shared_ptr<Skeleton> s(new Skeleton());
  s->parents_.resize(n);
  s->names_.resize(n);
  s->bind_model_.resize(n);
  s->bind_local_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const md5::MeshJoint& j = mesh.joints[i];
    const bool root = j.parent < 0;
    if (!root && static_cast<size_t>(j.parent) >= i) {
      return fail("joint " + std::to_string(i) + " (\"" + j.name + "\"): parent " + std::to_string(j.parent) +
                  " does not precede it");
    }
    s->parents_[i] = root ? -1 : j.parent;
    if (root) s->roots_.push_back(static_cast<int>(i));
    s->names_[i] = j.name;
    s->bind_model_[i] = Transform{j.position, quat_from_md5(j.orientation)};
    // Doom's default pose: parent-relative, r = rp^-1 r, t = rp^-1 (t - tp); a root's is its model pose.
    s->bind_local_[i] =
        root ? s->bind_model_[i] : compose(inverse(s->bind_model_[size_t(j.parent)]), s->bind_model_[i]);
  }
  std::vector<int> depth(n, 0);
  for (size_t i = 1; i < n; ++i) depth[i] = s->parents_[i] < 0 ? 0 : depth[size_t(s->parents_[i])] + 1;
  s->breadth_first_.resize(n);
  for (size_t i = 0; i < n; ++i) s->breadth_first_[i] = static_cast<int>(i);
  std::stable_sort(s->breadth_first_.begin(), s->breadth_first_.end(),
                   [&](int a, int b) { return depth[size_t(a)] < depth[size_t(b)]; });
  return std::shared_ptr<const Skeleton>(std::move(s));
}

int Skeleton::find(std::string_view name) const {
  for (size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return static_cast<int>(i);
  return -1;
}

}  // namespace guff
