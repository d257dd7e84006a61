#include "guff/config/sample_character.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>

#include "guff/base/atomic_file.h"
#include "guff/config/assets.h"
#include "guff/config/character.h"
#include "guff/config/planner.h"
#include "guff/rig/model.h"
#include "guff/tuning/plan.h"

namespace guff::config {
namespace {

// Blend lengths in playback frames at 60 fps: ~0.13 s for planned changes, ~0.1 s for reactions.
constexpr int kDeterministicBlend = 8;
constexpr int kEventBlend = 6;

// Picks each deterministic transition's start frame with the analysis: the latest frame that
// gives no warning (the blend then ends as close to the end of the current sequence as possible),
// else the frame with the fewest warnings.
Result<bool> choose_start_frames(v1::Character& c, const Model& model, const sample::SampleCharacter& soldier) {
  CharacterAssets assets;
  assets.model = model;
  for (const v1::Sequence& s : c.sequences())
    for (const sample::SampleClip& sc : soldier.clips)
      if (sc.name == s.name()) {
        auto clip = Clip::build(sc.anim, *model.skeleton, sc.name, s.anim());
        if (!clip) return clip.error();
        assets.clips.push_back(*clip);
      }
  if (auto e = resolve_plans(c, assets); !e.empty())
    return Error{"soldier.character.json", 0, 0, e.front().to_string()};
  tuning::PoseShaper shaper(*model.skeleton, model.mesh.get());
  std::vector<tuning::KeyframeShapes> shapes(assets.clips.size());
  std::vector<tuning::SequenceSpec> seqs(assets.clips.size());
  for (size_t i = 0; i < assets.clips.size(); ++i) {
    shapes[i] = tuning::shape_keyframes(shaper, *assets.clips[i]);
    seqs[i] = {c.sequences(int(i)).name(), assets.timed[i], c.sequences(int(i)).cycles(), &shapes[i]};
  }
  tuning::AnalysisOptions options;
  options.rubber_threshold = c.analysis().rubber_threshold();
  options.max_jump_risk = max_jump_risk_of(c);
  const auto specs = transition_specs(c);
  for (const tuning::TransitionSpec& t : specs) {
    if (!t.deterministic) continue;
    std::vector<tuning::TransitionSpec> group;
    for (const tuning::TransitionSpec& into : specs)
      if (into.following == t.current && into.index != t.index) group.push_back(into);
    group.push_back(t);
    const long long length = tuning::playback_length(assets.timed[size_t(t.current)]);
    long long best = t.start_frame;
    size_t best_count = SIZE_MAX;
    for (long long p = std::max<long long>(0, length - t.blend_frames); p >= 0; --p) {
      group.back().start_frame = p;
      size_t count = 0;
      for (const tuning::Warning& w : tuning::analyze_transitions(seqs, group, options))
        if (w.transition == t.index) ++count;
      if (count < best_count) {
        best_count = count;
        best = p;
      }
      if (count == 0) break;
    }
    c.mutable_transitions(t.index)->set_start_frame(static_cast<int>(best));
  }
  return true;
}

}  // namespace

Result<v1::Character> make_sample_character(const sample::SampleCharacter& soldier) {
  auto model = build_model(soldier.mesh, "soldier.md5mesh");
  if (!model) return model.error();
  v1::Character c;
  c.set_name("soldier");
  c.set_mesh("soldier.md5mesh");
  PlanOptions options;
  options.request.uniformity = true;
  options.request.evolution = tuning::Curve::kCubic;
  options.timing = 1.0;
  options.fps_ref = 60.0;
  tuning::PoseShaper shaper(*model->skeleton, model->mesh.get());
  std::map<std::string, long long> length;  // playback frames per sequence
  for (const sample::SampleClip& sc : soldier.clips) {
    auto clip = Clip::build(sc.anim, *model->skeleton, sc.name, sc.name + ".md5anim");
    if (!clip) return clip.error();
    const tuning::KeyframeShapes shapes = tuning::shape_keyframes(shaper, **clip);
    v1::Sequence s = plan_sequence(**clip, shapes, sc.name, sc.name + ".md5anim", sc.cycles,
                                   has_root_motion(**clip, tuning::shape_size(shapes)), options);
    const std::vector<int> plan(s.segments().begin(), s.segments().end());
    length[sc.name] = tuning::playback_length(tuning::apply_timing(plan, timing_of(s)));
    *c.add_sequences() = std::move(s);
  }
  const auto state = [&](const char* name, std::initializer_list<const char*> seqs, const char* what) {
    v1::State* s = c.add_states();
    s->set_name(name);
    for (const char* q : seqs) s->add_sequences(q);
    s->set_description(what);
  };
  state("idle", {"idle"}, "stands and breathes until it decides to patrol");
  state("patrol", {"walk"}, "walks its round");
  state("alert", {"alert"}, "has detected the enemy: looks round, rifle to the ready");
  state("attack", {"attack"}, "shoots at the enemy");
  state("shot", {"pain"}, "flinches from a hit");
  state("flee", {"run"}, "runs away until it feels safe");
  state("death", {"death"}, "falls and lies still");

  // A planned change: blends over the last frames of the current sequence, so it ends exactly when
  // the current does (no jump) without letting it cycle (no displace-and-back).
  const auto deterministic = [&](const char* from_state, const char* from_seq, const char* to, const char* to_state,
                                 const char* event) {
    v1::Transition* t = c.add_transitions();
    t->set_from_state(from_state);
    t->set_to(to);
    t->set_to_state(to_state);
    t->set_event(event);
    t->set_kind(v1::Transition::DETERMINISTIC);
    t->set_blend_frames(kDeterministicBlend);
    t->set_start_frame(static_cast<int>(length[from_seq] - kDeterministicBlend));
  };
  // A reaction to an event: may start at any frame; the current sequence is not allowed to cycle.
  const auto on_event = [&](const char* from_state, const char* to, const char* to_state, const char* event) {
    v1::Transition* t = c.add_transitions();
    t->set_from_state(from_state);
    t->set_to(to);
    t->set_to_state(to_state);
    t->set_event(event);
    t->set_kind(v1::Transition::NON_DETERMINISTIC);
    t->set_blend_frames(kEventBlend);
  };
  deterministic("idle", "idle", "walk", "patrol", "done");
  deterministic("patrol", "walk", "idle", "idle", "done");
  for (const char* from : {"idle", "patrol"}) on_event(from, "alert", "alert", "detect");
  deterministic("alert", "alert", "attack", "attack", "done");
  deterministic("attack", "attack", "alert", "alert", "done");
  // The enemy gone (out of the detection radius) when alert or attack ends: back to the round.
  // Same start frame as "done"; the FSM prefers a condition event over a plain sequence end.
  deterministic("alert", "alert", "walk", "patrol", "lost");
  deterministic("attack", "attack", "walk", "patrol", "lost");
  for (const char* from : {"idle", "patrol", "alert", "attack"}) on_event(from, "pain", "shot", "shot");
  deterministic("shot", "pain", "run", "flee", "done");
  deterministic("flee", "run", "walk", "patrol", "safe");
  // Paper section 5: a shot takes life; the one that takes the last of it kills, so death follows
  // the flinch (from "shot") rather than cutting into any pose.
  on_event("shot", "death", "death", "death");

  v1::FsmParameters* fsm = c.mutable_fsm();
  fsm->set_life(3);
  fsm->set_damage_per_shot(1);
  fsm->set_detection_radius(400.0);  // ~5.5 soldier heights (units are inches)
  fsm->set_attack_radius(250.0);
  fsm->set_safe_seconds(3.0);
  fsm->set_fps_ref(60.0);
  fsm->set_initial_state("idle");
  c.mutable_analysis()->set_max_jump_risk(0.2);
  // A shot while attacking flinches from the raised rifle into pain's rest pose: a real pose gap of
  // ~0.16 of the soldier's height that the default threshold (0.15) reports (tested). The designer
  // accepts it for this character (a hit is meant to look abrupt) with a threshold of 0.18.
  const double size = static_cast<double>(model->mesh->bind_bounds().size().z);
  c.mutable_analysis()->set_rubber_threshold(0.18 * size);
  const auto errors = validate_character(c);
  if (!errors.empty()) return Error{"soldier.character.json", 0, 0, errors.front().to_string()};
  if (auto chosen = choose_start_frames(c, *model, soldier); !chosen.ok()) return chosen.error();
  return c;
}

Result<std::string> write_sample_character(const sample::SampleCharacter& soldier, const std::string& dir) {
  auto c = make_sample_character(soldier);
  if (!c) return c.error();
  const std::string path = (std::filesystem::path(dir) / "soldier.character.json").string();
  const std::string text = character_to_json(*c);
  if (auto written = write_file_atomic(path, text); !written.ok()) return written.error();
  return path;
}

}  // namespace guff::config
