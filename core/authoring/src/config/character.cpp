#include "guff/config/character.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "guff/base/suggest.h"
#include "guff/behaviour/fsm.h"

namespace guff::config {
namespace {

constexpr int kMaxSegmentFrames = 100000;
constexpr int kMaxBlendFrames = 100000;
constexpr int kMaxStartFrame = 100000000;

std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

// "no sequence named \"runn\" (did you mean \"run\"?)".
std::string unknown_name(std::string_view kind, std::string_view name, const std::vector<std::string>& names) {
  std::vector<std::string_view> candidates(names.begin(), names.end());
  return "no " + std::string(kind) + " named " + in_quotes(name) + did_you_mean(name, candidates);
}

class Validator {
 public:
  explicit Validator(const v1::Character& c) : c_(c) {
    for (const auto& s : c.sequences()) sequence_names_.push_back(s.name());
    for (const auto& s : c.states()) state_names_.push_back(s.name());
  }

  std::vector<FieldError> run() {
    if (c_.name().empty()) add("name", "is required");
    if (c_.mesh().empty()) add("mesh", "is required (the .md5mesh file)");
    if (c_.sequences_size() == 0) add("sequences", "needs at least one sequence");
    for (int i = 0; i < c_.sequences_size(); ++i) sequence(i);
    for (int i = 0; i < c_.states_size(); ++i) state(i);
    for (int i = 0; i < c_.transitions_size(); ++i) transition(i);
    fsm();
    analysis();
    return std::move(errors_);
  }

 private:
  void add(std::string path, std::string message) { errors_.push_back({std::move(path), std::move(message)}); }

  bool finite_in(const std::string& path, double v, double lo, double hi, bool lo_open) {
    if (!std::isfinite(v)) {
      add(path, "must be a finite number");
      return false;
    }
    if (lo_open ? !(v > lo) : !(v >= lo)) {
      add(path, std::string("must be ") + (lo_open ? "> " : ">= ") + fmt(lo));
      return false;
    }
    if (v > hi) {
      add(path, "must be <= " + fmt(hi));
      return false;
    }
    return true;
  }
  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  void unique(const std::string& path, const std::vector<std::string>& names, int i, const char* list) {
    for (int j = 0; j < i; ++j)
      if (names[size_t(j)] == names[size_t(i)]) {
        add(path, in_quotes(names[size_t(i)]) + " is already the name of " + list + "[" + std::to_string(j) + "]");
        return;
      }
  }

  void sequence(int i) {
    const v1::Sequence& s = c_.sequences(i);
    const std::string p = "sequences[" + std::to_string(i) + "]";
    if (s.name().empty()) add(p + ".name", "is required");
    else unique(p + ".name", sequence_names_, i, "sequences");
    if (s.anim().empty()) add(p + ".anim", "is required (the .md5anim file)");
    for (int k = 0; k < s.segments_size(); ++k) {
      const std::string sp = p + ".segments[" + std::to_string(k) + "]";
      if (s.segments(k) < 0) add(sp, "must be >= 0");
      else if (s.segments(k) > kMaxSegmentFrames) add(sp, "must be <= " + std::to_string(kMaxSegmentFrames));
    }
    if (s.has_timing()) finite_in(p + ".timing", s.timing(), 0.0, 100.0, true);
    const v1::PlanSettings& plan = s.plan();
    const std::string pp = p + ".plan";
    if (!v1::PlanSettings::Method_IsValid(plan.method())) add(pp + ".method", "is not a known method");
    if (!v1::PlanSettings::Curve_IsValid(plan.evolution())) add(pp + ".evolution", "is not a known curve");
    if (plan.has_evolution_middle()) finite_in(pp + ".evolution_middle", plan.evolution_middle(), 0.0, 1.0, true);
    if (plan.has_exponent()) finite_in(pp + ".exponent", plan.exponent(), 0.0, 16.0, true);
    if (plan.total() < 0) add(pp + ".total", "must be >= 0");
    if (plan.min_frames() < 0) add(pp + ".min_frames", "must be >= 0");
    if (plan.has_max_frames() && plan.max_frames() < plan.min_frames())
      add(pp + ".max_frames", "must be >= min_frames (" + std::to_string(plan.min_frames()) + ")");
    finite_in(pp + ".tolerance", plan.tolerance(), 0.0, 1e30, false);
    finite_in(pp + ".max_error", plan.max_error(), 0.0, 1e30, false);
  }

  void state(int i) {
    const v1::State& s = c_.states(i);
    const std::string p = "states[" + std::to_string(i) + "]";
    if (s.name().empty()) add(p + ".name", "is required");
    else unique(p + ".name", state_names_, i, "states");
    if (s.sequences_size() == 0) add(p + ".sequences", "needs at least one sequence");
    for (int k = 0; k < s.sequences_size(); ++k) {
      const std::string sp = p + ".sequences[" + std::to_string(k) + "]";
      if (find_sequence(c_, s.sequences(k)) < 0) {
        add(sp, unknown_name("sequence", s.sequences(k), sequence_names_));
        continue;
      }
      for (int j = 0; j < k; ++j)
        if (s.sequences(j) == s.sequences(k)) {
          add(sp, in_quotes(s.sequences(k)) + " is already sequences[" + std::to_string(j) + "] of this state");
          break;
        }
    }
  }

  void transition(int i) {
    const v1::Transition& t = c_.transitions(i);
    const std::string p = "transitions[" + std::to_string(i) + "]";
    switch (t.from_case()) {
      case v1::Transition::kFromState:
        if (find_state(c_, t.from_state()) < 0)
          add(p + ".from_state", unknown_name("state", t.from_state(), state_names_));
        break;
      case v1::Transition::kFromSequence:
        if (find_sequence(c_, t.from_sequence()) < 0)
          add(p + ".from_sequence", unknown_name("sequence", t.from_sequence(), sequence_names_));
        break;
      case v1::Transition::FROM_NOT_SET: add(p, "needs from_state or from_sequence"); break;
    }
    if (t.to().empty()) add(p + ".to", "is required (the following sequence)");
    else if (find_sequence(c_, t.to()) < 0) add(p + ".to", unknown_name("sequence", t.to(), sequence_names_));
    if (!t.to_state().empty()) {
      const int st = find_state(c_, t.to_state());
      if (st < 0) {
        add(p + ".to_state", unknown_name("state", t.to_state(), state_names_));
      } else if (!t.to().empty()) {
        const auto& group = c_.states(st).sequences();
        if (std::find(group.begin(), group.end(), t.to()) == group.end())
          add(p + ".to", in_quotes(t.to()) + " is not one of state " + in_quotes(t.to_state()) + "'s sequences");
      }
    }
    custom_event(p, t.event());
    if (t.blend_frames() < 0) add(p + ".blend_frames", "must be >= 0");
    else if (t.blend_frames() > kMaxBlendFrames)
      add(p + ".blend_frames", "must be <= " + std::to_string(kMaxBlendFrames));
    switch (t.kind()) {
      case v1::Transition::DETERMINISTIC:
        if (!t.has_start_frame()) add(p + ".start_frame", "is required for a DETERMINISTIC transition");
        else if (t.start_frame() < 0) add(p + ".start_frame", "must be >= 0");
        else if (t.start_frame() > kMaxStartFrame)
          add(p + ".start_frame", "must be <= " + std::to_string(kMaxStartFrame));
        break;
      case v1::Transition::NON_DETERMINISTIC:
        if (t.has_start_frame())
          add(p + ".start_frame", "only DETERMINISTIC transitions have a start frame (this one starts on an event)");
        break;
      default: add(p + ".kind", "must be DETERMINISTIC or NON_DETERMINISTIC"); break;
    }
  }

  // Pending custom events are bits of a 32-bit mask (behaviour::kMaxFsmEvents, built-in ones
  // included): the transition that names one event too many is the error.
  void custom_event(const std::string& p, const std::string& event) {
    static constexpr const char* kBuiltin[] = {"", "done", "lost", "near", "safe", "detect", "shot", "death"};
    if (std::find(std::begin(kBuiltin), std::end(kBuiltin), event) != std::end(kBuiltin)) return;
    if (std::find(custom_events_.begin(), custom_events_.end(), event) != custom_events_.end()) return;
    custom_events_.push_back(event);
    constexpr size_t kMaxCustom = behaviour::kMaxFsmEvents - 7;
    if (custom_events_.size() == kMaxCustom + 1)
      add(p + ".event", in_quotes(event) + " is custom event " + std::to_string(kMaxCustom + 1) + "; at most " +
                            std::to_string(kMaxCustom) + " custom events (besides the 7 built-in ones) are supported");
  }

  void fsm() {
    const v1::FsmParameters& f = c_.fsm();
    if (f.life() < 0) add("fsm.life", "must be >= 0");
    if (f.has_damage_per_shot() && f.damage_per_shot() < 1) add("fsm.damage_per_shot", "must be >= 1");
    finite_in("fsm.detection_radius", f.detection_radius(), 0.0, 1e12, false);
    finite_in("fsm.attack_radius", f.attack_radius(), 0.0, 1e12, false);
    finite_in("fsm.safe_seconds", f.safe_seconds(), 0.0, 1e9, false);
    if (f.has_fps_ref()) finite_in("fsm.fps_ref", f.fps_ref(), 0.0, 1000.0, true);
    if (!f.initial_state().empty() && find_state(c_, f.initial_state()) < 0)
      add("fsm.initial_state", unknown_name("state", f.initial_state(), state_names_));
  }

  void analysis() {
    const v1::AnalysisSettings& a = c_.analysis();
    finite_in("analysis.rubber_threshold", a.rubber_threshold(), 0.0, 1e12, false);
    if (a.has_max_jump_risk()) finite_in("analysis.max_jump_risk", a.max_jump_risk(), 0.0, 1.0, false);
  }

  const v1::Character& c_;
  std::vector<std::string> sequence_names_, state_names_, custom_events_;
  std::vector<FieldError> errors_;
};

}  // namespace

std::vector<FieldError> validate_character(const v1::Character& character) { return Validator(character).run(); }

Result<v1::Character> parse_character(std::string_view json, std::string_view file_name) {
  v1::Character c;
  FieldPositions positions;
  auto errors = parse_character_json(json, c, &positions);
  if (errors.empty()) {
    errors = validate_character(c);
    locate(errors, positions);
  }
  if (!errors.empty()) return field_errors_to_error(std::string(file_name), errors);
  return c;
}

namespace {

std::string message_to_json(const google::protobuf::Message& m) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(m, &out, options);
  if (!status.ok()) return "{}\n";
  return out;
}

}  // namespace

std::string character_to_json(const v1::Character& character) { return message_to_json(character); }
std::string sequence_to_json(const v1::Sequence& sequence) { return message_to_json(sequence); }

std::string resolve_path(const std::string& dir, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || dir.empty()) return path;
  return (std::filesystem::path(dir) / p).lexically_normal().string();
}

CharacterFile read_character_file(const std::string& path) {
  CharacterFile f;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    f.errors.push_back({"", "is a directory, not a configuration file"});
    return f;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    f.errors.push_back({"", "cannot open file"});
    return f;
  }
  std::ostringstream text;
  text << in.rdbuf();
  LoadedCharacter& c = f.character;
  f.errors = parse_character_json(text.str(), c.config, &c.positions);
  if (f.errors.empty()) {
    f.errors = validate_character(c.config);
    locate(f.errors, c.positions);
  }
  if (!f.errors.empty()) return f;
  c.file = path;
  const std::string parent = std::filesystem::path(path).parent_path().string();
  c.dir = parent.empty() ? "." : parent;
  c.mesh_path = resolve_path(c.dir, c.config.mesh());
  for (const auto& s : c.config.sequences()) c.anim_paths.push_back(resolve_path(c.dir, s.anim()));
  return f;
}

Result<LoadedCharacter> load_character(const std::string& path) {
  CharacterFile f = read_character_file(path);
  if (!f.errors.empty()) return field_errors_to_error(path, f.errors);
  return std::move(f.character);
}

double timing_of(const v1::Sequence& s) { return s.has_timing() ? s.timing() : 1.0; }
double fps_ref_of(const v1::Character& c) { return c.fsm().has_fps_ref() ? c.fsm().fps_ref() : 60.0; }
double max_jump_risk_of(const v1::Character& c) {
  return c.analysis().has_max_jump_risk() ? c.analysis().max_jump_risk() : 0.2;
}

int find_sequence(const v1::Character& c, std::string_view name) {
  for (int i = 0; i < c.sequences_size(); ++i)
    if (c.sequences(i).name() == name) return i;
  return -1;
}

int find_state(const v1::Character& c, std::string_view name) {
  for (int i = 0; i < c.states_size(); ++i)
    if (c.states(i).name() == name) return i;
  return -1;
}

}  // namespace guff::config
