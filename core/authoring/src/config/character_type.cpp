#include "guff/config/character_type.h"

#include "guff/config/character.h"
#include "guff/config/sample_character.h"
#include "guff/rig/clip.h"

namespace guff::config {
namespace {

Error field_errors(const std::string& file, const std::vector<FieldError>& errors) {
  return field_errors_to_error(file, errors);
}

behaviour::FsmSpec fsm_spec(const v1::Character& c) {
  behaviour::FsmSpec f;
  f.name = c.name();
  for (const v1::State& s : c.states()) f.states.push_back({s.name(), {s.sequences().begin(), s.sequences().end()}});
  for (const v1::Transition& t : c.transitions()) {
    behaviour::TransitionSpec x;
    if (t.has_from_state()) x.from_state = t.from_state();
    else x.from_sequence = t.from_sequence();
    x.to = t.to();
    x.to_state = t.to_state();
    x.event = t.event();
    x.deterministic = t.kind() == v1::Transition::DETERMINISTIC;
    x.start_frame = t.start_frame();
    x.blend.blend_frames = t.blend_frames();
    x.blend.current_cycles = t.current_cycles();
    x.blend.following_cycles = t.following_cycles();
    x.blend.vertices = t.cross_fade() == v1::Transition::CROSS_FADE_VERTICES;
    f.transitions.push_back(std::move(x));
  }
  behaviour::FsmSettings& n = f.settings;
  n.life = c.fsm().life();
  n.damage_per_shot = c.fsm().has_damage_per_shot() ? c.fsm().damage_per_shot() : 1;
  n.detection_radius = static_cast<float>(c.fsm().detection_radius());
  n.attack_radius = static_cast<float>(c.fsm().attack_radius());
  n.safe_seconds = c.fsm().safe_seconds();
  n.fps_ref = fps_ref_of(c);
  f.initial_state = c.fsm().initial_state();
  return f;
}

}  // namespace

world::CharacterTypeSpec type_spec(const v1::Character& config, const CharacterAssets& assets) {
  world::CharacterTypeSpec spec;
  spec.name = config.name();
  spec.model = assets.model;
  for (int i = 0; i < config.sequences_size() && size_t(i) < assets.clips.size(); ++i) {
    const v1::Sequence& s = config.sequences(i);
    world::SequenceSpec q;
    q.name = s.name();
    q.clip = assets.clips[size_t(i)];
    if (size_t(i) < assets.timed.size()) q.counts = assets.timed[size_t(i)];
    q.cycles = s.cycles();
    q.root_motion = s.root_motion();
    spec.sequences.push_back(std::move(q));
  }
  spec.fsm = fsm_spec(config);
  return spec;
}

Result<std::shared_ptr<const world::CharacterType>> build_character_type(const v1::Character& config,
                                                                         const CharacterAssets& assets) {
  if (const auto errors = validate_character(config); !errors.empty()) return field_errors(config.name(), errors);
  if (assets.clips.size() != size_t(config.sequences_size()) || assets.timed.size() != assets.clips.size() ||
      !assets.model.skeleton)
    return Error{config.name(), 0, 0, "assets do not match the configuration (resolve them with config/assets.h)"};
  return world::CharacterType::build(type_spec(config, assets));
}

Result<std::shared_ptr<const world::CharacterType>> load_character_type(const std::string& json_path) {
  auto loaded = load_character(json_path);
  if (!loaded) return loaded.error();
  CharacterAssets assets;
  if (auto errors = load_assets(*loaded, assets); !errors.empty()) {
    locate(errors, loaded->positions);
    return field_errors(json_path, errors);
  }
  return build_character_type(loaded->config, assets);
}

Result<std::shared_ptr<const world::CharacterType>> sample_character_type(const sample::SampleCharacter& soldier,
                                                                          const v1::Character& config) {
  CharacterAssets assets;
  auto model = build_model(soldier.mesh, "soldier.md5mesh");
  if (!model) return model.error();
  assets.model = *model;
  for (const v1::Sequence& s : config.sequences()) {
    const sample::SampleClip* found = nullptr;
    for (const sample::SampleClip& c : soldier.clips)
      if (c.name + ".md5anim" == s.anim()) found = &c;
    if (found == nullptr) return Error{config.name(), 0, 0, "no sample clip for anim \"" + s.anim() + "\""};
    auto clip = Clip::build(found->anim, *model->skeleton, s.name(), s.anim());
    if (!clip) return clip.error();
    assets.clips.push_back(*clip);
  }
  if (const auto errors = resolve_plans(config, assets); !errors.empty()) return field_errors(config.name(), errors);
  return build_character_type(config, assets);
}

Result<std::shared_ptr<const world::CharacterType>> sample_character_type(const sample::SampleCharacter& soldier) {
  auto config = make_sample_character(soldier);
  if (!config) return config.error();
  return sample_character_type(soldier, *config);
}

}  // namespace guff::config
