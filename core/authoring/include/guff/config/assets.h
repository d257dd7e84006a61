#pragma once
// The files a character configuration names, loaded and checked against it: the model, one clip
// per sequence, and every segment plan made concrete (Doom's default where a sequence has none,
// then the timing factor). Also the transition analysis of a whole configuration.

#include <memory>
#include <string>
#include <vector>

#include "guff/config/character.h"
#include "guff/rig/model.h"
#include "guff/tuning/shapes.h"
#include "guff/tuning/transitions.h"

namespace guff::config {

struct CharacterAssets {
  Model model;
  std::vector<std::shared_ptr<const Clip>> clips;  // per sequence
  std::vector<std::vector<int>> plans;             // per sequence: counts before timing
  std::vector<std::vector<int>> timed;             // per sequence: counts with timing applied
};

// Loads the mesh and the anims and checks what needs them: each anim fits the mesh, each
// `segments` has keyframes - 1 values (or none), each deterministic start frame lies within every
// current sequence it applies to. Errors name the field ("sequences[1].anim: ...").
std::vector<FieldError> load_assets(const LoadedCharacter& character, CharacterAssets& out);
// The same checks for assets already in memory (clips built elsewhere, e.g. the sample soldier).
std::vector<FieldError> resolve_plans(const v1::Character& character, CharacterAssets& assets);

// The (current, following) pairs of every transition: a from_state gives one per sequence of the
// state. Names must be valid (validate_character).
std::vector<tuning::TransitionSpec> transition_specs(const v1::Character& character);

struct SequenceSummary {
  std::string name;
  int keyframes = 0;
  long long playback_frames = 0;  // L = sum (n_k + 1), timing applied
  bool cycles = false;
  double timing = 1.0;
};

// Rubber threshold when analysis.rubber_threshold is unset: this fraction of the model's size.
inline constexpr double kDefaultRubberFraction = 0.15;
double default_rubber_threshold(double model_size);

struct CheckReport {
  std::string file;
  std::vector<FieldError> errors;
  std::vector<tuning::Warning> warnings;
  std::vector<SequenceSummary> sequences;
  int transitions = 0;            // configured transitions
  int pairs = 0;                  // (current, following) pairs analysed
  double model_size = 0.0;        // largest extent of the bind-pose shape (model units)
  double rubber_threshold = 0.0;  // the thresholds used
  double max_jump_risk = 0.0;
  // 0 clean, 2 warnings only, 1 errors (the `guff tune check` exit code).
  int exit_code() const { return !errors.empty() ? 1 : warnings.empty() ? 0 : 2; }
};

// Runs the transition analysis over a configuration whose assets are loaded (shapes are skinned
// here; progress counts sequences).
void analyze_character(const v1::Character& character, const CharacterAssets& assets, CheckReport& report,
                       const tuning::Progress& progress = {});
// Reads the file, validates it, loads its assets and analyses it.
CheckReport check_character(const std::string& path, const tuning::Progress& progress = {});

// The guff.tune.check.v1 JSON document (README and docs/tuning.md describe it).
std::string check_report_json(const CheckReport& report);

}  // namespace guff::config
