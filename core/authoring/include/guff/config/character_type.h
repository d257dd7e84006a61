#pragma once
// From a character configuration (guff.config.v1.Character) to the runtime's CharacterType: the
// configuration is validated, its assets loaded and its plans resolved (assets.h), then turned
// into the plain CharacterTypeSpec the runtime builds from.

#include <memory>
#include <string>

#include "guff/base/result.h"
#include "guff/config/assets.h"
#include "guff/config/v1/character.pb.h"
#include "guff/sample/soldier.h"
#include "guff/world/character_type.h"

namespace guff::config {

// The runtime specification of a validated configuration whose assets are resolved.
world::CharacterTypeSpec type_spec(const v1::Character& config, const CharacterAssets& assets);

// Validates the configuration and builds the type from its loaded assets.
Result<std::shared_ptr<const world::CharacterType>> build_character_type(const v1::Character& config,
                                                                         const CharacterAssets& assets);
// Reads a character configuration file (JSON), loads its mesh and anims and builds the type.
Result<std::shared_ptr<const world::CharacterType>> load_character_type(const std::string& json_path);
// The built-in soldier with make_sample_character's configuration (figure 7).
Result<std::shared_ptr<const world::CharacterType>> sample_character_type(const sample::SampleCharacter& soldier);
// The same for a configuration that names the soldier's clips ("<clip>.md5anim"), e.g. a test's
// edited copy of the sample configuration.
Result<std::shared_ptr<const world::CharacterType>> sample_character_type(const sample::SampleCharacter& soldier,
                                                                          const v1::Character& config);

}  // namespace guff::config
