#include "guff/config/assets.h"

#include <algorithm>

#include "guff/base/json.h"
#include "guff/tuning/plan.h"

namespace guff::config {

double default_rubber_threshold(double model_size) { return kDefaultRubberFraction * model_size; }

std::vector<FieldError> resolve_plans(const v1::Character& c, CharacterAssets& assets) {
  std::vector<FieldError> errors;
  const double fps_ref = fps_ref_of(c);
  assets.plans.assign(size_t(c.sequences_size()), {});
  assets.timed.assign(size_t(c.sequences_size()), {});
  for (int i = 0; i < c.sequences_size() && size_t(i) < assets.clips.size(); ++i) {
    const v1::Sequence& s = c.sequences(i);
    const Clip* clip = assets.clips[size_t(i)].get();
    if (clip == nullptr) continue;
    const int segments = clip->num_frames() - 1;
    std::vector<int>& plan = assets.plans[size_t(i)];
    if (s.segments_size() == 0) {
      plan = tuning::doom_default_plan(segments, clip->frame_rate(), fps_ref);
    } else if (s.segments_size() != segments) {
      errors.push_back({"sequences[" + std::to_string(i) + "].segments",
                        "has " + std::to_string(s.segments_size()) + " values but " + s.anim() + " has " +
                            std::to_string(clip->num_frames()) + " keyframes: give " + std::to_string(segments) +
                            " values (one per keyframe pair) or none"});
      continue;
    } else {
      plan.assign(s.segments().begin(), s.segments().end());
    }
    assets.timed[size_t(i)] = tuning::apply_timing(plan, timing_of(s));
  }
  if (!errors.empty()) return errors;
  // Deterministic start frames must lie within every current sequence.
  for (const tuning::TransitionSpec& t : transition_specs(c)) {
    if (!t.deterministic) continue;
    const long long length = tuning::playback_length(assets.timed[size_t(t.current)]);
    if (t.start_frame > length)
      errors.push_back({"transitions[" + std::to_string(t.index) + "].start_frame",
                        std::to_string(t.start_frame) + " is past the end of \"" + c.sequences(t.current).name() +
                            "\" (" + std::to_string(length) + " playback frames)"});
  }
  return errors;
}

std::vector<FieldError> load_assets(const LoadedCharacter& character, CharacterAssets& out) {
  std::vector<FieldError> errors;
  auto model = load_model(character.mesh_path);
  if (!model) return {{"mesh", model.error().to_string()}};
  out.model = std::move(*model);
  out.clips.assign(size_t(character.config.sequences_size()), nullptr);
  for (int i = 0; i < character.config.sequences_size(); ++i) {
    auto clip = load_clip(character.anim_paths[size_t(i)], *out.model.skeleton, character.config.sequences(i).name());
    if (!clip) {
      errors.push_back({"sequences[" + std::to_string(i) + "].anim", clip.error().to_string()});
      continue;
    }
    out.clips[size_t(i)] = *clip;
  }
  if (!errors.empty()) return errors;
  return resolve_plans(character.config, out);
}

std::vector<tuning::TransitionSpec> transition_specs(const v1::Character& c) {
  std::vector<tuning::TransitionSpec> out;
  for (int i = 0; i < c.transitions_size(); ++i) {
    const v1::Transition& t = c.transitions(i);
    tuning::TransitionSpec spec;
    spec.index = i;
    spec.following = find_sequence(c, t.to());
    spec.deterministic = t.kind() == v1::Transition::DETERMINISTIC;
    spec.start_frame = t.start_frame();
    spec.blend_frames = t.blend_frames();
    spec.current_cycles = t.current_cycles();
    spec.following_cycles = t.following_cycles();
    if (spec.following < 0) continue;
    if (t.from_case() == v1::Transition::kFromSequence) {
      spec.current = find_sequence(c, t.from_sequence());
      if (spec.current >= 0) out.push_back(spec);
    } else if (t.from_case() == v1::Transition::kFromState) {
      const int st = find_state(c, t.from_state());
      if (st < 0) continue;
      for (const std::string& name : c.states(st).sequences()) {
        spec.current = find_sequence(c, name);
        if (spec.current >= 0) out.push_back(spec);
      }
    }
  }
  return out;
}

void analyze_character(const v1::Character& c, const CharacterAssets& assets, CheckReport& report,
                       const tuning::Progress& progress) {
  report.transitions = c.transitions_size();
  const auto specs = transition_specs(c);
  report.pairs = static_cast<int>(specs.size());
  // Only sequences that take part in a transition need their shapes.
  std::vector<char> used(size_t(c.sequences_size()), 0);
  for (const auto& t : specs) used[size_t(t.current)] = used[size_t(t.following)] = 1;
  tuning::PoseShaper shaper(*assets.model.skeleton, assets.model.mesh.get());
  std::vector<tuning::KeyframeShapes> shapes(size_t(c.sequences_size()));
  std::vector<tuning::SequenceSpec> seqs(size_t(c.sequences_size()));
  for (int i = 0; i < c.sequences_size(); ++i) {
    const v1::Sequence& s = c.sequences(i);
    seqs[size_t(i)].name = s.name();
    seqs[size_t(i)].segments = assets.timed[size_t(i)];
    seqs[size_t(i)].cycles = s.cycles();
    if (used[size_t(i)]) {
      shapes[size_t(i)] = tuning::shape_keyframes(shaper, *assets.clips[size_t(i)]);
      seqs[size_t(i)].shapes = &shapes[size_t(i)];
    }
    report.sequences.push_back({s.name(), assets.clips[size_t(i)]->num_frames(),
                                tuning::playback_length(assets.timed[size_t(i)]), s.cycles(), timing_of(s)});
    if (progress) progress(i + 1, c.sequences_size());
  }
  // The model's size from its bind pose (the same for every clip).
  {
    Aabb box = assets.model.mesh->bind_bounds();
    if (box.empty())
      for (const Transform& t : assets.model.skeleton->bind_model()) box.add(t.translation);
    const Vec3 e = box.empty() ? Vec3(0.0f) : box.size();
    report.model_size = static_cast<double>(std::max({e.x, e.y, e.z}));
  }
  tuning::AnalysisOptions options;
  options.rubber_threshold = c.analysis().rubber_threshold() > 0.0 ? c.analysis().rubber_threshold()
                                                                   : kDefaultRubberFraction * report.model_size;
  options.max_jump_risk = max_jump_risk_of(c);
  report.rubber_threshold = options.rubber_threshold;
  report.max_jump_risk = options.max_jump_risk;
  report.warnings = tuning::analyze_transitions(seqs, specs, options);
}

CheckReport check_character(const std::string& path, const tuning::Progress& progress) {
  CheckReport report;
  report.file = path;
  CharacterFile file = read_character_file(path);
  if (!file.errors.empty()) {
    report.errors = std::move(file.errors);
    return report;
  }
  CharacterAssets assets;
  report.errors = load_assets(file.character, assets);
  locate(report.errors, file.character.positions);  // "sequences[1].anim" -> where that anim is
  if (!report.errors.empty()) return report;
  analyze_character(file.character.config, assets, report, progress);
  return report;
}

std::string check_report_json(const CheckReport& r) {
  std::string out;
  JsonWriter w(out);
  w.begin_object();
  w.field("format", "guff.tune.check.v1");
  w.field("file", r.file);
  w.field("ok", r.errors.empty());
  w.field("clean", r.errors.empty() && r.warnings.empty());
  w.key("errors").begin_array();
  for (const FieldError& e : r.errors)
    w.begin_object()
        .field("path", e.path)
        .field("message", e.message)
        .field("line", e.line)
        .field("column", e.column)
        .field("text", e.located(r.file))
        .end_object();
  w.end_array();
  w.key("warnings").begin_array();
  for (const tuning::Warning& x : r.warnings) {
    w.begin_object()
        .field("kind", tuning::warning_name(x.kind))
        .field("transition", x.transition)
        .field("current", x.current)
        .field("following", x.following)
        .field("side", x.side)
        .field("current_frame", static_cast<long long>(x.current_frame))
        .field("following_frame", static_cast<long long>(x.following_frame))
        .field("value", x.value)
        .field("threshold", x.threshold);
    if (x.other_transition >= 0) w.field("other_transition", x.other_transition);
    w.field("message", x.message).field("fix", x.fix).end_object();
  }
  w.end_array();
  w.key("sequences").begin_array();
  for (const SequenceSummary& s : r.sequences)
    w.begin_object()
        .field("name", s.name)
        .field("keyframes", s.keyframes)
        .field("playback_frames", static_cast<long long>(s.playback_frames))
        .field("cycles", s.cycles)
        .field("timing", s.timing)
        .end_object();
  w.end_array();
  w.field("transitions", r.transitions).field("pairs", r.pairs);
  w.key("thresholds")
      .begin_object()
      .field("model_size", r.model_size)
      .field("rubber", r.rubber_threshold)
      .field("max_jump_risk", r.max_jump_risk)
      .end_object();
  w.end_object();
  out += '\n';
  return out;
}

}  // namespace guff::config
