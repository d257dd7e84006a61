#pragma once
// The scripted demo minute of the replicated-state tests (tests/world/anim_state_test.cpp,
// tests/wire/anim_state_demo_test.cpp, tests/client/sample_locally_test.cpp): a 60 Hz World of
// sample soldiers driven through every state and every configured transition of the soldier's
// FSM, with detections, ray hits, damage, deaths, forced states, interruptions (frozen blends,
// chains of them) and a despawn / respawn. Reactive on the soldiers' states, so the script holds
// whatever the clips' lengths are; deterministic, so every run is the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "guff/world/anim_state.h"
#include "guff/world/world.h"
#include "world/soldier.h"

namespace guff::test {

class DemoMinute {
 public:
  static constexpr double kTick = 1.0 / 60.0;
  static constexpr uint64_t kTicks = 3600;  // one minute

  DemoMinute() {
    EXPECT_TRUE(w.add_type(soldier_type()).ok());
    for (int i = 0; i < kSoldiers; ++i) enemies_[size_t(i)] = w.add_entity(world::EntityKind::kEnemy, park(i));
    // Three soldiers now, three on odd ticks (their clocks then fall between a 30 fps observer's
    // frames, so observers sample them one frame back).
    for (int i = 0; i < 3; ++i) spawn(i);
  }

  // Issues this tick's commands, ticks the world, records what changed. False after the minute.
  bool step() {
    const uint64_t t = w.tick_count() + 1;
    if (t > kTicks) return false;
    if (t == 2) spawn(3);
    if (t == 4) spawn(4);
    if (t == 6) spawn(5);
    direct(t);
    w.tick(kTick);
    record();
    return true;
  }

  world::World w;
  std::vector<world::CharacterId> ids = std::vector<world::CharacterId>(kSoldiers, world::kNoId);

  // What the minute went through: FSM states, (from, to) state changes, the deepest chain of
  // interruptions any character's frozen side had.
  std::set<std::string> states;
  std::set<std::pair<std::string, std::string>> changes;
  int deepest_freeze = 0;
  int deaths = 0;

  // The configured transitions of the soldier as (from state, to state).
  static std::set<std::pair<std::string, std::string>> configured() {
    std::set<std::pair<std::string, std::string>> out;
    const auto& fsm = soldier_type()->fsm();
    for (const auto& t : fsm.transitions())
      out.insert({fsm.state_name(t.from_state), fsm.state_name(t.to_state >= 0 ? t.to_state : t.from_state)});
    return out;
  }

 private:
  static constexpr int kSoldiers = 6;

  static Vec3 home(int i) { return Vec3(5000.0f * float(i), 0.0f, 0.0f); }
  static Vec3 park(int i) { return Vec3(5000.0f * float(i), -20000.0f, 40.0f); }

  void spawn(int i) {
    world::SpawnParams p;
    p.position = home(i);
    p.heading = 0.5f * float(i);
    p.state = i % 2 == 0 ? "idle" : "patrol";
    auto id = w.spawn("soldier", p);
    ASSERT_TRUE(id.ok()) << id.error().to_string();
    if (ids[size_t(i)] == world::kNoId) phase_[size_t(i)] = 0;  // a respawn keeps its script's place
    since_[size_t(i)] = w.tick_count();
    last_[size_t(i)].clear();
    ids[size_t(i)] = *id;
  }

  world::CharacterView view(int i) const { return w.view(ids[size_t(i)]); }
  bool in(int i, std::string_view state) const { return view(i).state == state; }
  bool blending(int i) const { return !view(i).following.empty(); }
  void enemy_near(int i, float distance = 300.0f) {
    const Vec3 p = view(i).world.translation;
    w.move_entity(enemies_[size_t(i)], p + Vec3(distance, 0.0f, 40.0f));
  }
  void enemy_away(int i) { w.move_entity(enemies_[size_t(i)], park(i)); }
  // Moves soldier i's script on when `cond` holds (at least `wait` ticks after the last move).
  bool next(int i, bool cond, uint64_t wait = 1) {
    if (!cond || w.tick_count() < since_[size_t(i)] + wait) return false;
    ++phase_[size_t(i)];
    since_[size_t(i)] = w.tick_count();
    return true;
  }

  // The script, one small plan per soldier (phases advance when the soldier shows the state the
  // next command needs).
  void direct(uint64_t t) {
    // 0: found while idle, attacks, loses the enemy while attacking; later a blend is interrupted
    //    by a shot, and two more shots within the flinch's blend kill it (a chain of two frozen sides).
    switch (phase_[0]) {
      case 0:
        if (next(0, in(0, "idle") && t > 90)) enemy_near(0);
        break;
      case 1: next(0, in(0, "attack") && !blending(0)); break;
      case 2: next(0, in(0, "alert") && !blending(0)); break;
      case 3:
        if (next(0, in(0, "attack") && !blending(0))) enemy_away(0);
        break;
      case 4: next(0, in(0, "patrol") && !blending(0), 120); break;
      case 5:
        if (next(0, blending(0) && view(0).blend_weight < 0.4f && t > 1500)) w.damage(ids[0]);
        break;
      case 6:
        if (next(0, true, 2)) w.damage(ids[0]);
        break;
      case 7:
        if (next(0, true, 2)) w.damage(ids[0]);
        break;
      default: break;
    }
    // 1: found while patrolling, loses the enemy while alert; a shot in patrol; later forced into
    //    idle in the middle of a blend.
    switch (phase_[1]) {
      case 0:
        if (next(1, in(1, "patrol") && !blending(1) && t > 60)) enemy_near(1);
        break;
      case 1:
        if (next(1, in(1, "alert") && !blending(1))) enemy_away(1);
        break;
      case 2: next(1, in(1, "patrol") && !blending(1), 60); break;
      case 3:
        if (next(1, in(1, "patrol") && !blending(1), 30)) w.damage(ids[1]);
        break;
      case 4: next(1, in(1, "patrol") && !blending(1), 60); break;
      case 5:
        if (next(1, blending(1) && t > 2000)) w.force_state(ids[1], "idle");
        break;
      default: break;
    }
    // 2: shot while idle (a ray from its enemy), flees, calms down; later killed while fleeing
    //    (the death fallback).
    switch (phase_[2]) {
      case 0:
        if (next(2, in(2, "idle") && !blending(2) && t > 200)) {
          const Vec3 at = view(2).world.translation + Vec3(0.0f, 0.0f, 40.0f);
          const Vec3 from = at + Vec3(-2000.0f, 0.0f, 0.0f);
          w.move_entity(enemies_[2], from);
          w.fire(world::Shot{enemies_[2], from, at - from});
        }
        break;
      case 1:
        if (next(2, in(2, "flee"))) enemy_away(2);
        break;
      case 2: next(2, in(2, "patrol"), 30); break;
      case 3:
        if (next(2, in(2, "flee") || t > 2400)) w.force_state(ids[2], "flee");
        break;
      case 4:
        if (next(2, in(2, "flee") && !blending(2), 30)) w.damage(ids[2], 2);
        break;
      default: break;
    }
    // 3: shot while patrolling; then a forced state change while it flees.
    switch (phase_[3]) {
      case 0:
        if (next(3, in(3, "patrol") && !blending(3) && t > 300)) w.damage(ids[3]);
        break;
      case 1:
        if (next(3, in(3, "flee") && !blending(3), 30)) w.force_state(ids[3], "alert");
        break;
      default: break;
    }
    // 4: shot while alert.
    switch (phase_[4]) {
      case 0:
        if (next(4, in(4, "idle") || in(4, "patrol"))) enemy_near(4);
        break;
      case 1:
        if (next(4, in(4, "alert") && !blending(4), 10)) w.damage(ids[4]);
        break;
      case 2:
        if (next(4, in(4, "shot"))) enemy_away(4);
        break;
      default: break;
    }
    // 5: shot while attacking, killed in the flinch; despawned, and a new soldier takes its slot.
    switch (phase_[5]) {
      case 0:
        if (next(5, t > 400)) enemy_near(5);
        break;
      case 1:
        if (next(5, in(5, "attack") && !blending(5), 20)) w.damage(ids[5]);
        break;
      case 2:
        if (next(5, in(5, "shot"), 1)) w.damage(ids[5], 2);
        break;
      case 3:
        if (next(5, in(5, "death"), 600)) {
          enemy_away(5);
          w.despawn(ids[5]);
          spawn(5);
        }
        break;
      default: break;
    }
  }

  void record() {
    for (size_t i = 0; i < ids.size(); ++i) {
      const world::CharacterView v = w.view(ids[i]);
      if (v.type == nullptr) continue;
      const std::string now(v.state);
      states.insert(now);
      if (!last_[i].empty() && last_[i] != now) {
        changes.insert({last_[i], now});
        deaths += now == "death";
      }
      last_[i] = now;
      world::AnimState s;
      if (w.anim_state(v.id, 0.0, s) && s.core.frozen) deepest_freeze = std::max(deepest_freeze, s.freeze_depth);
    }
  }

  world::EntityId enemies_[kSoldiers] = {};
  int phase_[kSoldiers] = {};
  uint64_t since_[kSoldiers] = {};
  std::string last_[kSoldiers];
};

}  // namespace guff::test
