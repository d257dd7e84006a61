#include "guff/world/character_type.h"

#include "guff/config/character.h"
#include "guff/config/sample_character.h"
#include "guff/rig/clip.h"

namespace guff::world {
namespace {

Error field_errors(const std::string& file, const std::vector<config::FieldError>& errors) {
  std::string text;
  for (const config::FieldError& e : errors) text += (text.empty() ? "" : "\n") + e.to_string();
  return Error{file, 0, 0, text};
}

}  // namespace

int CharacterType::find_sequence(std::string_view name) const {
  for (size_t i = 0; i < sequences_.size(); ++i)
    if (sequences_[i].name() == name) return static_cast<int>(i);
  return -1;
}

Result<std::shared_ptr<const CharacterType>> CharacterType::build(const config::v1::Character& config,
                                                                  const config::CharacterAssets& assets) {
  if (const auto errors = config::validate_character(config); !errors.empty())
    return field_errors(config.name(), errors);
  if (assets.clips.size() != size_t(config.sequences_size()) || assets.timed.size() != assets.clips.size() ||
      !assets.model.skeleton)
    return Error{config.name(), 0, 0, "assets do not match the configuration (resolve them with config/assets.h)"};
  std::shared_ptr<CharacterType> type(new CharacterType());
  type->config_ = config;
  type->model_ = assets.model;
  type->sequences_.reserve(assets.clips.size());
  for (int i = 0; i < config.sequences_size(); ++i) {
    const config::v1::Sequence& s = config.sequences(i);
    type->sequences_.emplace_back(s.name(), assets.clips[size_t(i)], assets.timed[size_t(i)], s.cycles(),
                                  s.root_motion());
  }
  auto fsm = behaviour::FsmDefinition::build(config, type->sequences_);
  if (!fsm) return fsm.error();
  type->fsm_ = std::move(*fsm);
  return std::shared_ptr<const CharacterType>(std::move(type));
}

Result<std::shared_ptr<const CharacterType>> CharacterType::load(const std::string& json_path) {
  auto loaded = config::load_character(json_path);
  if (!loaded) return loaded.error();
  config::CharacterAssets assets;
  if (const auto errors = config::load_assets(*loaded, assets); !errors.empty())
    return field_errors(json_path, errors);
  return build(loaded->config, assets);
}

Result<std::shared_ptr<const CharacterType>> CharacterType::from_sample(const sample::SampleCharacter& soldier,
                                                                        const config::v1::Character& config) {
  config::CharacterAssets assets;
  auto model = build_model(soldier.mesh, "soldier.md5mesh");
  if (!model) return model.error();
  assets.model = *model;
  for (const config::v1::Sequence& s : config.sequences()) {
    const sample::SampleClip* found = nullptr;
    for (const sample::SampleClip& c : soldier.clips)
      if (c.name + ".md5anim" == s.anim()) found = &c;
    if (found == nullptr) return Error{config.name(), 0, 0, "no sample clip for anim \"" + s.anim() + "\""};
    auto clip = Clip::build(found->anim, *model->skeleton, s.name(), s.anim());
    if (!clip) return clip.error();
    assets.clips.push_back(*clip);
  }
  if (const auto errors = config::resolve_plans(config, assets); !errors.empty())
    return field_errors(config.name(), errors);
  return build(config, assets);
}

Result<std::shared_ptr<const CharacterType>> CharacterType::from_sample(const sample::SampleCharacter& soldier) {
  auto config = config::make_sample_character(soldier);
  if (!config) return config.error();
  return from_sample(soldier, *config);
}

}  // namespace guff::world
