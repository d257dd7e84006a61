#pragma once
// The character FSM (paper section 5, figure 7): the definition is built once per character type
// from its configuration and shared (like Godot's state machine resource); each character carries
// only a small FsmState.
//
// States play a group of sequences (the configuration's State.sequences; the first unless a
// transition names another). Transitions come from the configuration; their `event` names what
// fires them:
//   non-deterministic (start at whatever frame the event comes):
//     "detect"  an enemy's sphere (fsm.detection_radius) touches the character's OBB;
//     "shot"    a ray hit the character this tick (or a damage command);
//     "death"   life reached 0 (fsm.life > 0). A state without its own "death" transition uses the
//               first configured one's target and blend, so death is reachable from every state;
//               a state that has a "shot" transition flinches first and dies from there (the
//               sample soldier's design: death follows the flinch);
//   deterministic (start when the playing sequence crosses start_frame, if the guard holds):
//     "done"    always (the sequence got there: "sequence end");
//     "lost"    no enemy is detected;
//     "near"    an enemy is within fsm.attack_radius of the OBB;
//     "safe"    no threat (detection or hit) for fsm.safe_seconds ("calm again");
//   any other name fires when sent (World::send_event), at once if non-deterministic, else at its
//   frame.
// Priority within a tick: death, shot, detect, custom non-deterministic events, then the
// deterministic transitions in configuration order, "done" after the guarded ones.
// A deterministic transition whose sequence is held at its end (played once) stays available
// while the clock sits at or after its frame, so a refused (waiting) or unguarded one starts late.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"
#include "guff/playback/sequence.h"
#include "guff/playback/transition.h"

namespace guff::behaviour {

enum class EventKind : uint8_t { kDone, kLost, kNear, kSafe, kDetect, kShot, kDeath, kCustom };
EventKind event_kind(std::string_view name);

struct TransitionDef {
  int32_t from_state = -1;     // the transition applies in this state...
  int32_t from_sequence = -1;  // ...or whenever this sequence is the one playing (-1: any of the state's)
  int32_t to_sequence = 0;
  int32_t to_state = -1;  // -1: the state does not change
  int32_t event = 0;      // index into FsmDefinition::events()
  EventKind kind = EventKind::kDone;
  bool deterministic = false;
  int64_t start_frame = 0;  // deterministic only
  playback::BlendParams blend;
};

struct StateDef {
  std::string name;
  std::vector<int32_t> sequences;  // indices into the type's sequences; [0] is the default
};

// The FSM's numbers as a specification gives them (FsmSpec::settings); FsmDefinition keeps them
// in its FsmParams.
struct FsmSettings {
  int32_t life = 0;  // 0: immortal
  int32_t damage_per_shot = 1;
  float detection_radius = 0.0f;
  float attack_radius = 0.0f;
  double safe_seconds = 0.0;
  double fps_ref = 60.0;
};

struct FsmParams : FsmSettings {
  int32_t initial_state = 0;  // resolved from FsmSpec::initial_state
  int32_t default_blend = 6;  // playback frames of a forced state change
};

// The FSM as plain data, by name: what a character configuration says (guff::authoring turns
// guff.config.v1.Character into this; a game may fill it in code).
struct StateSpec {
  std::string name;
  std::vector<std::string> sequences;  // names of the type's sequences; [0] is the default
};

struct TransitionSpec {
  std::string from_state;     // applies in this state when not empty...
  std::string from_sequence;  // ...else whenever this sequence plays
  std::string to;             // the following sequence
  std::string to_state;       // empty: the state does not change
  std::string event;          // empty: "done"
  bool deterministic = false;
  int64_t start_frame = 0;  // deterministic only
  playback::BlendParams blend;
};

// Custom events are pending bits of FsmState::custom_events: at most this many events in all
// (the 7 built-in ones included); FsmDefinition::build rejects a specification with more.
inline constexpr size_t kMaxFsmEvents = 32;

struct FsmSpec {
  std::string name;  // names the specification in errors (the character type's name)
  std::vector<StateSpec> states;
  std::vector<TransitionSpec> transitions;
  FsmSettings settings;
  std::string initial_state;  // empty: the first state
};

class FsmDefinition {
 public:
  // From a specification whose sequences are `sequences`. A specification without states gets
  // one state per sequence, named after it. Fails (naming the field) on a name that refers to
  // no sequence or state, or on more than kMaxFsmEvents events.
  static Result<FsmDefinition> build(const FsmSpec& spec, std::span<const playback::Sequence> sequences);

  std::span<const StateDef> states() const { return states_; }
  std::span<const TransitionDef> transitions() const { return transitions_; }
  std::span<const std::string> events() const { return events_; }
  const FsmParams& params() const { return params_; }
  const std::string& state_name(int32_t s) const { return states_[size_t(s)].name; }
  int32_t find_state(std::string_view name) const;
  int32_t find_event(std::string_view name) const;  // -1 when unknown

  // Transitions that may fire in `state` while `sequence` plays, in priority order (built once).
  std::span<const int32_t> candidates(int32_t state) const;
  // The fallback death transition (-1 when none is configured).
  int32_t death_fallback() const { return death_fallback_; }

 private:
  std::vector<StateDef> states_;
  std::vector<TransitionDef> transitions_;
  std::vector<std::string> events_;
  std::vector<std::vector<int32_t>> candidates_;
  FsmParams params_;
  int32_t death_fallback_ = -1;
};

// Per-character FSM state: plain value.
struct FsmState {
  int32_t state = 0;
  int32_t life = 0;
  uint32_t custom_events = 0;  // pending sent events (bit i: event i; the first 32 events)
  int32_t pending_hits = 0;    // hits to apply this tick
  int32_t forced_state = -1;   // a forced state change to make this tick
  bool dead = false;           // life reached 0 (the death transition has been taken or awaits)
  double last_threat = 0.0;    // clock (frames) of the last detection or hit
  uint64_t state_tick = 0;     // tick when `state` was entered
};

// What the character perceives this tick (computed by the world from the previous tick's pose).
struct Perception {
  bool detected = false;  // an enemy sphere touches the OBB
  bool near = false;      // an enemy within attack_radius of the OBB
  double clock = 0.0;     // the character's clock (frames) after this tick's advance
};

// The decision of one tick.
struct Decision {
  int32_t transition = -1;    // the transition to start (-1: none)
  int32_t forced_state = -1;  // or a forced state to enter (its default sequence)
  double at = 0.0;            // frames into the new blend (a deterministic overshoot)
};

// Applies pending hits and events to `fsm`, then picks what to start. `step` is the animator's
// advance of this tick (the active sequence's clock crossing). Pure: no allocation.
Decision decide(const FsmDefinition& def, FsmState& fsm, const Perception& seen, const playback::AnimatorStep& step,
                std::span<const playback::Sequence> sequences);

// After a transition or a forced change has started (the animator accepted it): the state it enters.
void enter(const FsmDefinition& def, FsmState& fsm, const Decision& d, uint64_t tick);

}  // namespace guff::behaviour
