#include "guff/behaviour/fsm.h"

#include <algorithm>
#include <cmath>

#include <iterator>

namespace guff::behaviour {
namespace {

// The built-in events, at fixed indices (their bits in FsmState::custom_events too).
constexpr const char* kBuiltin[] = {"done", "lost", "near", "safe", "detect", "shot", "death"};

int priority(const TransitionDef& t) {
  if (!t.deterministic) {
    switch (t.kind) {
      case EventKind::kDeath: return 0;
      case EventKind::kShot: return 1;
      case EventKind::kDetect: return 2;
      default: return 3;
    }
  }
  return t.kind == EventKind::kDone ? 5 : 4;
}

}  // namespace

EventKind event_kind(std::string_view name) {
  if (name == "done" || name.empty()) return EventKind::kDone;
  if (name == "lost") return EventKind::kLost;
  if (name == "near") return EventKind::kNear;
  if (name == "safe") return EventKind::kSafe;
  if (name == "detect") return EventKind::kDetect;
  if (name == "shot") return EventKind::kShot;
  if (name == "death") return EventKind::kDeath;
  return EventKind::kCustom;
}

int32_t FsmDefinition::find_state(std::string_view name) const {
  for (size_t i = 0; i < states_.size(); ++i)
    if (states_[i].name == name) return static_cast<int32_t>(i);
  return -1;
}

int32_t FsmDefinition::find_event(std::string_view name) const {
  for (size_t i = 0; i < events_.size(); ++i)
    if (events_[i] == name) return static_cast<int32_t>(i);
  return -1;
}

std::span<const int32_t> FsmDefinition::candidates(int32_t state) const {
  if (state < 0 || size_t(state) >= candidates_.size()) return {};
  return candidates_[size_t(state)];
}

Result<FsmDefinition> FsmDefinition::build(const FsmSpec& c, std::span<const playback::Sequence> sequences) {
  FsmDefinition d;
  const auto fail = [&](const std::string& what) { return Error{c.name, 0, 0, what}; };
  const auto seq_index = [&](const std::string& name) -> int32_t {
    for (size_t i = 0; i < sequences.size(); ++i)
      if (sequences[i].name() == name) return static_cast<int32_t>(i);
    return -1;
  };
  for (const char* e : kBuiltin) d.events_.emplace_back(e);
  if (c.states.empty()) {
    for (size_t i = 0; i < sequences.size(); ++i) d.states_.push_back({sequences[i].name(), {int32_t(i)}});
  }
  for (size_t i = 0; i < c.states.size(); ++i) {
    StateDef s;
    s.name = c.states[i].name;
    for (const std::string& q : c.states[i].sequences) {
      const int32_t k = seq_index(q);
      if (k < 0) return fail("states[" + std::to_string(i) + "]: no sequence named \"" + q + "\"");
      s.sequences.push_back(k);
    }
    if (s.sequences.empty()) return fail("states[" + std::to_string(i) + "]: no sequence");
    d.states_.push_back(std::move(s));
  }
  for (size_t i = 0; i < c.transitions.size(); ++i) {
    const TransitionSpec& t = c.transitions[i];
    const std::string where = "transitions[" + std::to_string(i) + "]";
    TransitionDef x;
    if (!t.from_state.empty()) {
      x.from_state = d.find_state(t.from_state);
      if (x.from_state < 0) return fail(where + ".from_state: no state \"" + t.from_state + "\"");
    } else {
      x.from_sequence = seq_index(t.from_sequence);
      if (x.from_sequence < 0) return fail(where + ".from_sequence: no sequence \"" + t.from_sequence + "\"");
    }
    x.to_sequence = seq_index(t.to);
    if (x.to_sequence < 0) return fail(where + ".to: no sequence \"" + t.to + "\"");
    if (!t.to_state.empty()) {
      x.to_state = d.find_state(t.to_state);
      if (x.to_state < 0) return fail(where + ".to_state: no state \"" + t.to_state + "\"");
    }
    x.kind = event_kind(t.event);
    const std::string event = t.event.empty() ? "done" : t.event;
    x.event = d.find_event(event);
    if (x.event < 0) {
      if (d.events_.size() >= kMaxFsmEvents)
        return fail(where + ".event: \"" + event + "\" would be event " + std::to_string(d.events_.size() + 1) +
                    "; at most " + std::to_string(kMaxFsmEvents) + " events (7 built-in + " +
                    std::to_string(kMaxFsmEvents - std::size(kBuiltin)) + " custom) are supported");
      x.event = static_cast<int32_t>(d.events_.size());
      d.events_.push_back(event);
    }
    x.deterministic = t.deterministic;
    x.start_frame = t.start_frame;
    x.blend = t.blend;
    if (x.kind == EventKind::kDeath && !x.deterministic && d.death_fallback_ < 0)
      d.death_fallback_ = static_cast<int32_t>(d.transitions_.size());
    d.transitions_.push_back(x);
  }
  d.candidates_.resize(d.states_.size());
  for (size_t s = 0; s < d.states_.size(); ++s) {
    std::vector<int32_t>& list = d.candidates_[s];
    const StateDef& st = d.states_[s];
    for (size_t i = 0; i < d.transitions_.size(); ++i) {
      const TransitionDef& t = d.transitions_[i];
      const bool applies = t.from_state == static_cast<int32_t>(s) ||
                           (t.from_state < 0 &&
                            std::find(st.sequences.begin(), st.sequences.end(), t.from_sequence) != st.sequences.end());
      if (applies) list.push_back(static_cast<int32_t>(i));
    }
    std::stable_sort(list.begin(), list.end(), [&](int32_t a, int32_t b) {
      return priority(d.transitions_[size_t(a)]) < priority(d.transitions_[size_t(b)]);
    });
  }
  FsmParams& p = d.params_;
  static_cast<FsmSettings&>(p) = c.settings;
  p.initial_state = 0;
  if (!c.initial_state.empty()) {
    p.initial_state = d.find_state(c.initial_state);
    if (p.initial_state < 0) return fail("fsm.initial_state: no state \"" + c.initial_state + "\"");
  }
  if (d.states_.empty()) return fail("no state and no sequence");
  return d;
}

namespace {

bool bit(const FsmState& f, int32_t event) { return event < 32 && (f.custom_events >> event) & 1u; }

// Whether a transition's condition holds this tick (for a deterministic one: at its frame).
bool guard(const FsmDefinition& def, const FsmState& f, const Perception& seen, const playback::AnimatorStep& step,
           const TransitionDef& t, bool pending_shot) {
  if (bit(f, t.event)) return true;
  switch (t.kind) {
    case EventKind::kDone: return t.deterministic || step.active_wrapped || step.active_held;
    case EventKind::kLost: return !seen.detected;
    case EventKind::kNear: return seen.near;
    case EventKind::kSafe: return seen.clock - f.last_threat >= def.params().safe_seconds * def.params().fps_ref;
    case EventKind::kDetect: return seen.detected;
    case EventKind::kShot: return pending_shot;
    case EventKind::kDeath: return f.dead;
    case EventKind::kCustom: return false;
  }
  return false;
}

// Whether the active clock crossed start frame s during the step (linear frames, wraps unrolled:
// the first s + k L in (from, to]), and how far past it the clock is now.
bool crossed(const playback::AnimatorStep& step, int64_t s, int64_t length, double& overshoot) {
  const double sf = static_cast<double>(s);
  if (step.active_held) {
    // Held at the end: every frame up to L stays available (a late start).
    if (sf <= step.active_to + 1e-9) {
      overshoot = std::max(0.0, step.active_to - std::max(sf, step.active_from));
      return true;
    }
    return false;
  }
  if (!(step.active_to > step.active_from)) return false;
  double first = sf;
  if (length > 0 && first <= step.active_from) {
    const double l = static_cast<double>(length);
    first += std::floor((step.active_from - first) / l + 1.0) * l;
  }
  if (first > step.active_from && first <= step.active_to + 1e-9) {
    overshoot = std::max(0.0, step.active_to - first);
    return true;
  }
  return false;
}

}  // namespace

Decision decide(const FsmDefinition& def, FsmState& f, const Perception& seen, const playback::AnimatorStep& step,
                std::span<const playback::Sequence> sequences) {
  Decision d;
  const FsmParams& p = def.params();
  if (f.pending_hits > 0) {
    if (p.life > 0 && !f.dead) {
      f.life -= f.pending_hits * p.damage_per_shot;
      if (f.life <= 0) {
        f.life = 0;
        f.dead = true;
      }
    }
    f.last_threat = seen.clock;
    f.custom_events |= 1u << 5;  // "shot"
    f.pending_hits = 0;
  }
  if (bit(f, 6)) f.dead = true;  // a "death" event sent by command
  if (seen.detected) f.last_threat = seen.clock;
  if (f.forced_state >= 0) {
    d.forced_state = f.forced_state;
    return d;
  }
  const bool pending_shot = bit(f, 5);
  const std::span<const int32_t> list = def.candidates(f.state);
  bool has_death = false, has_shot = false;
  for (int32_t i : list) {
    const TransitionDef& t = def.transitions()[size_t(i)];
    has_death |= !t.deterministic && t.kind == EventKind::kDeath;
    has_shot |= !t.deterministic && t.kind == EventKind::kShot;
  }
  // Death is reachable from everywhere: a state that can neither die nor flinch uses the fallback.
  if (f.dead && !has_death && !(has_shot && pending_shot) && def.death_fallback() >= 0) {
    const TransitionDef& t = def.transitions()[size_t(def.death_fallback())];
    if (t.to_state != f.state && !(t.to_state < 0 && step.active_sequence == t.to_sequence)) {
      d.transition = def.death_fallback();
      return d;
    }
  }
  for (int32_t i : list) {
    const TransitionDef& t = def.transitions()[size_t(i)];
    if (t.from_sequence >= 0 && t.from_sequence != step.active_sequence) continue;
    if (!t.deterministic) {
      if (guard(def, f, seen, step, t, pending_shot)) {
        d.transition = i;
        return d;
      }
      continue;
    }
    double overshoot = 0.0;
    const int64_t length = sequences[size_t(step.active_sequence)].length();
    if (crossed(step, t.start_frame, length, overshoot) && guard(def, f, seen, step, t, pending_shot)) {
      d.transition = i;
      d.at = overshoot;
      return d;
    }
  }
  // A shot this state does not react to is over (it only took life).
  if (!has_shot) f.custom_events &= ~(1u << 5);
  return d;
}

void enter(const FsmDefinition& def, FsmState& f, const Decision& d, uint64_t tick) {
  int32_t to = -1;
  if (d.forced_state >= 0) {
    to = d.forced_state;
    f.forced_state = -1;
  } else if (d.transition >= 0) {
    to = def.transitions()[size_t(d.transition)].to_state;
  }
  if (to >= 0 && to != f.state) {
    f.state = to;
    f.state_tick = tick;
  }
  // Every event pending is answered by the change (or belongs to the state just left).
  f.custom_events = 0;
}

}  // namespace guff::behaviour
