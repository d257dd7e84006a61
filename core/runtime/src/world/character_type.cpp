#include "guff/world/character_type.h"

#include "guff/rig/clip.h"

namespace guff::world {

int CharacterType::find_sequence(std::string_view name) const {
  for (size_t i = 0; i < sequences_.size(); ++i)
    if (sequences_[i].name() == name) return static_cast<int>(i);
  return -1;
}

Result<std::shared_ptr<const CharacterType>> CharacterType::build(CharacterTypeSpec spec) {
  const auto fail = [&](const std::string& what) { return Error{spec.name, 0, 0, what}; };
  if (spec.name.empty()) return fail("the type has no name");
  if (!spec.model.skeleton) return fail("the model has no skeleton");
  if (spec.sequences.empty()) return fail("the type has no sequence");
  std::shared_ptr<CharacterType> type(new CharacterType());
  type->sequences_.reserve(spec.sequences.size());
  for (size_t i = 0; i < spec.sequences.size(); ++i) {
    const SequenceSpec& s = spec.sequences[i];
    const std::string where = "sequences[" + std::to_string(i) + "]";
    if (s.name.empty()) return fail(where + ".name: empty");
    for (size_t j = 0; j < i; ++j)
      if (spec.sequences[j].name == s.name) return fail(where + ".name: \"" + s.name + "\" is used twice");
    if (!s.clip) return fail(where + ": no clip");
    if (s.clip->num_joints() != spec.model.skeleton->num_joints())
      return fail(where + ": the clip has " + std::to_string(s.clip->num_joints()) + " joints, the skeleton " +
                  std::to_string(spec.model.skeleton->num_joints()));
    if (!s.counts.empty() && s.counts.size() + 1 != size_t(s.clip->num_frames()))
      return fail(where + ".counts: " + std::to_string(s.counts.size()) + " values for " +
                  std::to_string(s.clip->num_frames()) + " keyframes (need keyframes - 1)");
    type->sequences_.emplace_back(s.name, s.clip, s.counts, s.cycles, s.root_motion);
  }
  if (spec.fsm.name.empty()) spec.fsm.name = spec.name;
  auto fsm = behaviour::FsmDefinition::build(spec.fsm, type->sequences_);
  if (!fsm) return fsm.error();
  type->name_ = std::move(spec.name);
  type->model_ = std::move(spec.model);
  type->fsm_ = std::move(*fsm);
  return std::shared_ptr<const CharacterType>(std::move(type));
}

}  // namespace guff::world
