// Custom FSM events are bits of a 32-bit mask (7 built-in + 25 custom): one more is an error when
// the configuration is validated (with its position) and when a type is built from a plain spec.
#include <gtest/gtest.h>

#include <string>

#include "guff/behaviour/fsm.h"
#include "guff/config/character.h"
#include "guff/config/character_type.h"
#include "guff/config/sample_character.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

// The sample soldier's configuration with `n` extra transitions idle -> idle, each on its own
// custom event "e0".."e<n-1>".
config::v1::Character with_custom_events(int n) {
  config::v1::Character c = *config::make_sample_character(soldier_data());
  for (int i = 0; i < n; ++i) {
    config::v1::Transition* t = c.add_transitions();
    t->set_from_state("idle");
    t->set_to("idle");
    t->set_event("e" + std::to_string(i));
    t->set_kind(config::v1::Transition::NON_DETERMINISTIC);
  }
  return c;
}

TEST(FsmEvents, TwentyFiveCustomEventsBuildAndEachCanBeSent) {
  const config::v1::Character c = with_custom_events(int(behaviour::kMaxFsmEvents) - 7);
  EXPECT_TRUE(config::validate_character(c).empty());
  auto type = config::sample_character_type(soldier_data(), c);
  ASSERT_TRUE(type.ok()) << type.error().to_string();
  EXPECT_EQ((*type)->fsm().events().size(), behaviour::kMaxFsmEvents);
  EXPECT_EQ((*type)->fsm().find_event("e24"), int32_t(behaviour::kMaxFsmEvents) - 1);
}

TEST(FsmEvents, ATwentySixthCustomEventIsAnErrorAtItsTransition) {
  const config::v1::Character c = with_custom_events(int(behaviour::kMaxFsmEvents) - 7 + 1);
  const auto errors = config::validate_character(c);
  ASSERT_EQ(errors.size(), 1u);
  const int index = c.transitions_size() - 1;
  EXPECT_EQ(errors[0].to_string(), "transitions[" + std::to_string(index) +
                                       "].event: \"e25\" is custom event 26; at most 25 custom events (besides "
                                       "the 7 built-in ones) are supported");
  // Through the JSON reader the error carries the line and column of that transition's event.
  const std::string json = config::character_to_json(c);
  auto parsed = config::parse_character(json, "many.character.json");
  ASSERT_FALSE(parsed.ok());
  const std::string text = parsed.error().to_string();
  const size_t at = json.rfind("\"e25\"");
  ASSERT_NE(at, std::string::npos);
  int line = 1;
  for (size_t i = 0; i < at; ++i) line += json[i] == '\n';
  EXPECT_EQ(text.rfind("many.character.json:" + std::to_string(line) + ":", 0), 0u) << text;
  EXPECT_NE(text.find("transitions[" + std::to_string(index) + "].event"), std::string::npos) << text;
  // Reusing an event already counted is not a new one.
  config::v1::Character again = with_custom_events(25);
  config::v1::Transition* reuse = again.add_transitions();
  reuse->CopyFrom(again.transitions(again.transitions_size() - 2));
  reuse->set_from_state("patrol");
  reuse->set_to("idle");
  const auto none = config::validate_character(again);
  EXPECT_TRUE(none.empty()) << none.front().to_string();
}

TEST(FsmEvents, TheRuntimeRejectsTooManyEventsFromAPlainSpec) {
  // Built without the configuration: the FSM definition itself refuses the 33rd event.
  const auto& sequences = soldier_type()->sequences();
  behaviour::FsmSpec spec;
  spec.name = "many";
  spec.states.push_back({"idle", {"idle"}});
  for (size_t i = 0; i < behaviour::kMaxFsmEvents - 7 + 1; ++i) {
    behaviour::TransitionSpec t;
    t.from_state = "idle";
    t.to = "idle";
    t.event = "e" + std::to_string(i);
    spec.transitions.push_back(t);
  }
  auto def = behaviour::FsmDefinition::build(spec, sequences);
  ASSERT_FALSE(def.ok());
  EXPECT_EQ(def.error().to_string(),
            "many: transitions[25].event: \"e25\" would be event 33; at most 32 events (7 built-in + 25 custom) are "
            "supported");
  spec.transitions.pop_back();
  EXPECT_TRUE(behaviour::FsmDefinition::build(spec, sequences).ok());
}

}  // namespace
}  // namespace guff::test
