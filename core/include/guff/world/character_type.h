#pragma once
// CharacterType: everything characters of one kind share, immutable after build: the skeleton
// and mesh, one playback::Sequence per configured sequence, the FSM definition and the
// configuration itself. Build it once, hand it to any number of Worlds as shared_ptr<const>.

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/behaviour/fsm.h"
#include "guff/config/assets.h"
#include "guff/config/v1/character.pb.h"
#include "guff/core/result.h"
#include "guff/playback/sequence.h"
#include "guff/rig/model.h"
#include "guff/sample/soldier.h"

namespace guff::world {

class CharacterType {
 public:
  // Reads a character configuration file (JSON), loads its mesh and anims and builds the type.
  static Result<std::shared_ptr<const CharacterType>> load(const std::string& json_path);
  // From a validated configuration and its loaded assets (config/assets.h).
  static Result<std::shared_ptr<const CharacterType>> build(const config::v1::Character& config,
                                                            const config::CharacterAssets& assets);
  // The built-in soldier with config::make_sample_character's configuration (figure 7).
  static Result<std::shared_ptr<const CharacterType>> from_sample(const sample::SampleCharacter& soldier);
  // The same for a configuration that names the soldier's clips ("<clip>.md5anim"), e.g. a test's
  // edited copy of the sample configuration.
  static Result<std::shared_ptr<const CharacterType>> from_sample(const sample::SampleCharacter& soldier,
                                                                  const config::v1::Character& config);

  const std::string& name() const { return config_.name(); }
  const config::v1::Character& config() const { return config_; }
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
  config::v1::Character config_;
  Model model_;
  std::vector<playback::Sequence> sequences_;
  behaviour::FsmDefinition fsm_;
};

}  // namespace guff::world
