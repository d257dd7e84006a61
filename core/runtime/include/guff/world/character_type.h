#pragma once
// CharacterType: everything characters of one kind share, immutable after build: the skeleton
// and mesh, one playback::Sequence per sequence and the FSM definition. Build it once from a
// CharacterTypeSpec (plain data: guff::authoring makes one from a character configuration, see
// guff/config/character_type.h; a game may fill it in code) and hand it to any number of Worlds
// as shared_ptr<const>.

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"
#include "guff/behaviour/fsm.h"
#include "guff/playback/sequence.h"
#include "guff/rig/model.h"

namespace guff::world {

struct SequenceSpec {
  std::string name;
  std::shared_ptr<const Clip> clip;  // built against the model's skeleton
  std::vector<int> counts;           // intermediate frames per segment, timing applied (keyframes - 1)
  bool cycles = false;
  bool root_motion = false;
};

struct CharacterTypeSpec {
  std::string name;
  Model model;
  std::vector<SequenceSpec> sequences;
  behaviour::FsmSpec fsm;  // names refer to `sequences`
};

class CharacterType {
 public:
  // Fails (naming the type and the field) when a clip is missing or does not fit the skeleton,
  // a sequence's counts do not match its keyframes, names repeat, or the FSM does not build.
  static Result<std::shared_ptr<const CharacterType>> build(CharacterTypeSpec spec);

  const std::string& name() const { return name_; }
  const Skeleton& skeleton() const { return *model_.skeleton; }
  const Mesh* mesh() const { return model_.mesh.get(); }
  const Model& model() const { return model_; }
  int num_joints() const { return model_.skeleton->num_joints(); }
  std::span<const playback::Sequence> sequences() const { return sequences_; }
  int find_sequence(std::string_view name) const;  // -1 when unknown
  const behaviour::FsmDefinition& fsm() const { return fsm_; }
  double fps_ref() const { return fsm_.params().fps_ref; }

 private:
  CharacterType() = default;
  std::string name_;
  Model model_;
  std::vector<playback::Sequence> sequences_;
  behaviour::FsmDefinition fsm_;
};

}  // namespace guff::world
