// The built-in soldier's configuration: made by the planner, clean under the analysis.
#include "guff/config/sample_character.h"

#include <gtest/gtest.h>

#include "guff/config/assets.h"
#include "guff/rig/model.h"

namespace guff::config {
namespace {

struct Soldier {
  sample::SampleCharacter character = sample::make_soldier();
  v1::Character config;
  CharacterAssets assets;
  Soldier() {
    auto c = make_sample_character(character);
    EXPECT_TRUE(c) << c.error().to_string();
    if (c) config = *c;
    auto model = build_model(character.mesh, "soldier");
    EXPECT_TRUE(model);
    assets.model = *model;
    for (const v1::Sequence& s : config.sequences())
      for (const auto& clip : character.clips)
        if (clip.name == s.name()) assets.clips.push_back(*Clip::build(clip.anim, *model->skeleton, clip.name));
    const auto errors = resolve_plans(config, assets);
    EXPECT_TRUE(errors.empty()) << errors.front().to_string();
  }
};

const Soldier& soldier() {
  static const Soldier s;
  return s;
}

TEST(ConfigSample, SoldierConfigurationIsPlannedAndValid) {
  const v1::Character& c = soldier().config;
  EXPECT_TRUE(validate_character(c).empty());
  EXPECT_EQ(c.sequences_size(), static_cast<int>(soldier().character.clips.size()));
  for (const char* state : {"idle", "patrol", "alert", "attack", "shot", "flee", "death"})
    EXPECT_GE(find_state(c, state), 0) << state;
  EXPECT_EQ(c.states(find_state(c, "shot")).sequences(0), "pain");
  EXPECT_EQ(c.states(find_state(c, "flee")).sequences(0), "run");
  for (const v1::Sequence& s : c.sequences()) {
    EXPECT_EQ(s.plan().method(), v1::PlanSettings::UNIFORMITY) << s.name();
    EXPECT_EQ(s.plan().evolution(), v1::PlanSettings::CUBIC) << s.name();
    EXPECT_GT(s.segments_size(), 0);
  }
  EXPECT_TRUE(c.sequences(find_sequence(c, "walk")).root_motion());
  EXPECT_FALSE(c.sequences(find_sequence(c, "idle")).root_motion());
  EXPECT_TRUE(c.sequences(find_sequence(c, "walk")).cycles());
  EXPECT_FALSE(c.sequences(find_sequence(c, "death")).cycles());
}

TEST(ConfigSample, SoldierTransitionsAreClean) {
  CheckReport report;
  analyze_character(soldier().config, soldier().assets, report);
  for (const auto& w : report.warnings) ADD_FAILURE() << w.message;
  EXPECT_EQ(report.exit_code(), 0);
  EXPECT_GT(report.pairs, 10);
}

TEST(ConfigSample, DefaultRubberThresholdFlagsTheShotWhileAttacking) {
  // The configuration raises the rubber threshold on purpose; with the default the analysis
  // reports the one transition whose poses really are far apart.
  v1::Character c = soldier().config;
  c.mutable_analysis()->clear_rubber_threshold();
  CheckReport report;
  analyze_character(c, soldier().assets, report);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_EQ(report.warnings[0].kind, tuning::WarningKind::kRubber);
  EXPECT_EQ(report.warnings[0].current, "attack");
  EXPECT_EQ(report.warnings[0].following, "pain");
  EXPECT_NEAR(report.rubber_threshold, kDefaultRubberFraction * report.model_size, 1e-9);
}

}  // namespace
}  // namespace guff::config
