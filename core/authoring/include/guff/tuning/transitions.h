#pragma once
// Transition analysis: warns, before the game runs, about the four artefacts of linear blending
// that the paper lists (section 4). Inputs are plain structs (the config module builds them from a
// character configuration); docs/tuning.md states every condition exactly.
//
// Frames are playback frames (timing applied). A blend of B frames starting at frame p0 of the
// current sequence (length L_a) aligns current frame p0 + j with following frame j, j = 0..B.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/tuning/shapes.h"

namespace guff::tuning {

struct SequenceSpec {
  std::string name;
  std::vector<int> segments;  // effective counts (timing applied), keyframes - 1 values
  bool cycles = false;
  const KeyframeShapes* shapes = nullptr;  // keyframe shapes for the rubber test; null: not measured
};

// One (current sequence, following sequence) pair of a configured transition; a transition from a
// state gives one pair per sequence of the state.
struct TransitionSpec {
  int index = 0;    // the transition's position in the configuration (transitions[index])
  int current = 0;  // index into the sequences
  int following = 0;
  bool deterministic = false;
  long long start_frame = 0;  // deterministic only
  long long blend_frames = 0;
  bool current_cycles = false;
  bool following_cycles = false;
};

// Rubber compares the centred shapes of aligned frames (vertices lerped between the keyframes
// around each playback frame), as a mean distance estimated on at most ~1024 evenly strided points.
struct AnalysisOptions {
  double rubber_threshold = 0.0;  // mean centred vertex distance (model units); <= 0: no rubber test
  double max_jump_risk = 0.2;     // non-deterministic jump: allowed fraction of start frames
};

enum class WarningKind { kRubber, kJump, kDisplaceAndBack, kHitAndBack };
std::string_view warning_name(WarningKind k);  // "rubber", "jump", "displace_and_back", "hit_and_back"

struct Warning {
  WarningKind kind = WarningKind::kRubber;
  int transition = 0;              // transitions[transition] of the configuration
  int other_transition = -1;       // hit_and_back: the transition into the current sequence it collides with
  std::string current, following;  // sequence names
  std::string side;                // "current" or "following": whose frames the effect is about
  long long current_frame = 0;     // playback frame of the current sequence where it shows
  long long following_frame = 0;   // playback frame of the following sequence where it shows
  double value = 0.0;              // what was measured (rubber: distance; jump/displace: frames over or
                                   // risk; hit_and_back: start frame)
  double threshold = 0.0;          // the limit it broke
  std::string message;             // one line for people, naming sequences and frames
  std::string fix;                 // a suggested change to the configuration
};

// All warnings, in transition order (then by kind). Specs whose sequence indices are out of range
// are skipped.
std::vector<Warning> analyze_transitions(std::span<const SequenceSpec> sequences,
                                         std::span<const TransitionSpec> transitions, const AnalysisOptions& options);

}  // namespace guff::tuning
