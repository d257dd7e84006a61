// The figure-7 FSM on the sample soldier (every configured transition), the guarded events on a
// small chain type, and the scripted scenario: an enemy walks in, shoots three times, the soldier
// dies; checked tick by tick.
#include <gtest/gtest.h>

#include <string>

#include "guff/world/world.h"
#include "world/fixtures.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

constexpr double kTick = 1.0 / 60.0;

struct Soldier {
  world::World w;
  world::CharacterId id = 0;
  explicit Soldier(const char* state = "", world::WorldOptions o = {}) : w(o) {
    EXPECT_TRUE(w.add_type(soldier_type()).ok());
    world::SpawnParams p;
    p.state = state;
    id = *w.spawn("soldier", p);
  }
  world::CharacterView v() const { return w.view(id); }
  // Ticks until the state changes (or `limit` ticks); returns the tick count it took.
  int until_state_changes(int limit) {
    const std::string from(v().state);
    for (int i = 1; i <= limit; ++i) {
      w.tick(kTick);
      if (v().state != from) return i;
    }
    return -1;
  }
};

int64_t length_of(const char* sequence) {
  const auto t = soldier_type();
  return t->sequences()[size_t(t->find_sequence(sequence))].length();
}
int64_t start_of(const char* from_state, const char* event) {
  const auto t = soldier_type();
  const auto& fsm = t->fsm();
  for (const auto& tr : fsm.transitions())
    if (tr.from_state == fsm.find_state(from_state) && fsm.events()[size_t(tr.event)] == event) return tr.start_frame;
  return -1;
}

TEST(FsmSoldier, IdleToPatrolAndBackOnSequenceEnd) {
  ASSERT_TRUE(soldier_type());
  Soldier s;
  EXPECT_EQ(s.v().state, "idle");
  EXPECT_EQ(s.until_state_changes(1000), start_of("idle", "done"));
  EXPECT_EQ(s.v().state, "patrol");
  EXPECT_EQ(s.v().following, "walk");
  EXPECT_EQ(s.until_state_changes(1000), start_of("patrol", "done"));
  EXPECT_EQ(s.v().state, "idle");
}

TEST(FsmSoldier, DetectFromIdleAndPatrol) {
  for (const char* state : {"idle", "patrol"}) {
    Soldier far(state), near(state);
    far.w.add_entity(world::EntityKind::kEnemy, Vec3(2000.0f, 0.0f, 0.0f));
    near.w.add_entity(world::EntityKind::kEnemy, Vec3(300.0f, 100.0f, 0.0f));
    far.w.tick(kTick);
    near.w.tick(kTick);
    EXPECT_EQ(far.v().state, state);
    EXPECT_EQ(near.v().state, "alert") << state;
    EXPECT_EQ(near.v().following, "alert");
  }
}

TEST(FsmSoldier, DetectionIsTheSphereAgainstTheOrientedBox) {
  // The soldier faces +Y (heading 90 degrees); the enemy is just outside / inside the radius
  // measured from the box, not from the origin.
  const float r = float(soldier_type()->fsm().params().detection_radius);
  for (float extra : {-1.0f, 1.0f}) {
    world::World w;
    ASSERT_TRUE(w.add_type(soldier_type()).ok());
    world::SpawnParams p;
    p.heading = 1.5707963f;
    const auto id = *w.spawn("soldier", p);
    const auto box = w.view(id).bounds;
    // After the turn the model's -X side (box.min.x) points to world -Y... its +Y side to world -X.
    const float reach = -box.min.y;  // the box's extent towards world +X (model -Y)
    w.add_entity(world::EntityKind::kEnemy, Vec3(reach + r + extra, 0.0f, 30.0f));
    w.tick(kTick);
    EXPECT_EQ(w.view(id).state, extra < 0 ? "alert" : "idle") << extra;
  }
}

TEST(FsmSoldier, AlertAndAttackAlternateOnSequenceEnd) {
  Soldier s("alert");
  s.w.add_entity(world::EntityKind::kEnemy, Vec3(200.0f, 0.0f, 0.0f));
  EXPECT_EQ(s.until_state_changes(1000), start_of("alert", "done"));
  EXPECT_EQ(s.v().state, "attack");
  EXPECT_EQ(s.until_state_changes(1000), start_of("attack", "done"));
  EXPECT_EQ(s.v().state, "alert");
}

TEST(FsmSoldier, EnemyLostReturnsAlertAndAttackToPatrol) {
  for (const char* state : {"alert", "attack"}) {
    Soldier s(state);
    const auto enemy = s.w.add_entity(world::EntityKind::kEnemy, Vec3(200.0f, 0.0f, 0.0f));
    for (int i = 0; i < 10; ++i) s.w.tick(kTick);
    ASSERT_EQ(s.v().state, state);
    // The enemy walks away: the state plays to its planned transition frame, then goes back to
    // the round instead of alternating (10 ticks already played).
    s.w.move_entity(enemy, Vec3(3000.0f, 0.0f, 0.0f));
    EXPECT_EQ(s.until_state_changes(1000) + 10, start_of(state, "lost")) << state;
    EXPECT_EQ(s.v().state, "patrol") << state;
    EXPECT_EQ(s.v().following, "walk") << state;
  }
  // Lost is a guard on the planned frame, not an event: with the enemy still near, alert goes on
  // to attack (AlertAndAttackAlternateOnSequenceEnd), and it never fires mid-sequence.
  Soldier s("alert");
  for (int i = 0; i < start_of("alert", "lost") - 2; ++i) s.w.tick(kTick);
  EXPECT_EQ(s.v().state, "alert");
}

TEST(FsmSoldier, ShotFromEveryStateThatReacts) {
  for (const char* state : {"idle", "patrol", "alert", "attack"}) {
    Soldier s(state);
    for (int i = 0; i < 5; ++i) s.w.tick(kTick);
    ASSERT_TRUE(s.w.damage(s.id));
    s.w.tick(kTick);
    EXPECT_EQ(s.v().state, "shot") << state;
    EXPECT_EQ(s.v().following, "pain");
    EXPECT_EQ(s.v().life, 2);
  }
}

TEST(FsmSoldier, ShotThenFleeOnPainEnd) {
  Soldier s("idle");
  s.w.damage(s.id);
  s.w.tick(kTick);
  ASSERT_EQ(s.v().state, "shot");
  // The pain blend started on tick 1 at pain frame 0; flee starts at pain's start frame.
  EXPECT_EQ(s.until_state_changes(1000) + 1, start_of("shot", "done") + 1);
  EXPECT_EQ(s.v().state, "flee");
  EXPECT_EQ(s.v().following, "run");
}

TEST(FsmSoldier, FleeToPatrolWhenSafeAgain) {
  // Safe after safe_seconds without threat, tested when run crosses its start frame.
  const double safe_frames = soldier_type()->fsm().params().safe_seconds * 60.0;
  const int64_t s0 = start_of("flee", "safe"), L = length_of("run");
  int64_t expect = s0;
  while (double(expect) < safe_frames) expect += L;
  Soldier calm("flee");
  EXPECT_EQ(calm.until_state_changes(2000), expect);
  EXPECT_EQ(calm.v().state, "patrol");
  // With an enemy in sight (it keeps 100 units behind the runner) it never feels safe.
  Soldier chased("flee");
  const auto enemy = chased.w.add_entity(world::EntityKind::kEnemy, Vec3(-100.0f, 0.0f, 0.0f));
  for (int i = 0; i < 1000; ++i) {
    chased.w.move_entity(enemy, chased.v().world.translation - Vec3(100.0f, 0.0f, 0.0f));
    chased.w.tick(kTick);
    ASSERT_EQ(chased.v().state, "flee") << i;
  }
}

TEST(FsmSoldier, DeathWhenLifeRunsOutThenHolds) {
  Soldier s("shot");
  s.w.damage(s.id, 3);
  s.w.tick(kTick);
  EXPECT_EQ(s.v().life, 0);
  EXPECT_EQ(s.v().state, "death");
  for (int i = 0; i < 200; ++i) s.w.tick(kTick);
  EXPECT_TRUE(s.v().ended);
  EXPECT_EQ(s.v().sequence, "death");
  EXPECT_DOUBLE_EQ(s.v().frame, double(length_of("death")));
  const auto before = std::vector<Transform>(s.v().local.begin(), s.v().local.end());
  s.w.damage(s.id);
  s.w.add_entity(world::EntityKind::kEnemy, Vec3(50.0f, 0.0f, 0.0f));
  for (int i = 0; i < 30; ++i) s.w.tick(kTick);
  EXPECT_EQ(s.v().state, "death");
  EXPECT_EQ(max_joint_distance(before, s.v().local), 0.0f);
}

TEST(FsmSoldier, DeathFromAStateWithoutItsOwnDeathTransition) {
  Soldier s("flee");  // flee has neither shot nor death transitions: the fallback applies
  s.w.damage(s.id, 3);
  s.w.tick(kTick);
  EXPECT_EQ(s.v().state, "death");
  EXPECT_EQ(s.v().following, "death");
}

TEST(FsmSoldier, ForcedStatesAndUnknownNames) {
  Soldier s;
  EXPECT_TRUE(s.w.force_state(s.id, "flee"));
  EXPECT_FALSE(s.w.force_state(s.id, "dance"));
  EXPECT_FALSE(s.w.send_event(s.id, "no_such_event"));
  s.w.tick(kTick);
  EXPECT_EQ(s.v().state, "flee");
  EXPECT_EQ(s.v().following, "run");
}

// ---- guarded deterministic events on a chain type ------------------------------------------

ChainBuilder guarded() {
  ChainBuilder b;
  b.sequence("look", chain_anim(5, 0.0f, 0.1f), {3, 3, 3, 3}, true);
  b.sequence("rest", chain_anim(5, 0.0f, 0.0f), {3, 3, 3, 3}, true);
  b.sequence("hit", chain_anim(5, 0.0f, 0.3f), {3, 3, 3, 3}, true);
  b.state("watch", {"look"});
  b.state("calm", {"rest"});
  b.state("fight", {"hit"});
  b.transition("watch", "hit", "fight", "near", true, 2, 4);
  b.transition("watch", "rest", "calm", "lost", true, 2, 8);
  b.c.mutable_fsm()->set_detection_radius(50.0);
  b.c.mutable_fsm()->set_attack_radius(5.0);
  return b;
}

std::string state_after(float enemy_x, int ticks) {
  world::World w;
  EXPECT_TRUE(w.add_type(guarded().build()).ok());
  const auto id = *w.spawn("chain");
  if (enemy_x > 0.0f) w.add_entity(world::EntityKind::kEnemy, Vec3(enemy_x, 0.0f, 0.0f));
  for (int i = 0; i < ticks; ++i) w.tick(kTick);
  return std::string(w.view(id).state);
}

TEST(FsmGuards, NearLostAndNeither) {
  // The chain's box spans x in [-1, 30]: an enemy at 33 is 3 away (near), at 60 detected only.
  EXPECT_EQ(state_after(33.0f, 3), "watch");
  EXPECT_EQ(state_after(33.0f, 4), "fight");  // at the "near" frame
  EXPECT_EQ(state_after(0.0f, 7), "watch");
  EXPECT_EQ(state_after(0.0f, 8), "calm");     // nobody in sight: lost at its frame
  EXPECT_EQ(state_after(60.0f, 40), "watch");  // seen, not near: neither fires, ever
}

// ---- the scripted scenario ------------------------------------------------------------------

TEST(FsmScenario, EnemyWalksInShootsThreeTimesSoldierDies) {
  Soldier s("patrol");
  const world::EntityId enemy = s.w.add_entity(world::EntityKind::kEnemy, Vec3(1000.0f, 0.0f, 40.0f));
  const float radius = float(soldier_type()->fsm().params().detection_radius);
  // The script: the enemy walks in along -X at 4 units a tick; shoots at ticks 150, 200 and 260.
  const int shots[] = {150, 200, 260};
  std::string last_state = "patrol";
  double last_frame = s.v().frame;
  std::string last_sequence(s.v().sequence);
  float gap_then = 0.0f;
  int detected_at = -1, shot_at = -1, fled_at = -1, died_at = -1, hits = 0;
  for (int tick = 1; tick <= 520; ++tick) {
    Vec3 pos(std::max(1000.0f - 4.0f * float(tick), 150.0f), 0.0f, 40.0f);
    s.w.move_entity(enemy, pos);
    bool fired = false;
    for (int t : shots)
      if (t == tick) {
        world::Shot shot;
        shot.shooter = enemy;
        const Vec3 target = transform_point(s.v().world, s.v().bounds.centre());
        shot.origin = pos;
        shot.direction = target - pos;
        s.w.fire(shot);
        fired = true;
      }
    s.w.tick(kTick);
    const auto v = s.v();
    const std::string state(v.state), sequence(v.sequence);
    if (fired) {
      ASSERT_EQ(s.w.shot_results().size(), 1u);
      EXPECT_EQ(s.w.shot_results()[0].hit, s.id) << tick;
      ++hits;
    }
    // Life falls by one exactly at each hit.
    EXPECT_EQ(v.life, 3 - hits) << tick;
    // Frame by frame: the current sequence advances one playback frame a tick, unless it wrapped,
    // held its end, or a blend handed over to a new current sequence.
    if (sequence == last_sequence && !v.ended && v.frame > last_frame) {
      EXPECT_DOUBLE_EQ(v.frame, last_frame + 1.0) << tick;
    }
    if (state != last_state) {
      if (state == "alert") {
        detected_at = tick;
        gap_then = pos.x - v.world.translation.x;  // the soldier walked towards the enemy meanwhile
      }
      if (state == "shot") shot_at = tick;
      if (state == "flee") fled_at = tick;
      if (state == "death") died_at = tick;
      // Every change of state starts a blend (never a cut).
      EXPECT_FALSE(v.following.empty()) << tick << " " << state;
      EXPECT_FLOAT_EQ(v.blend_weight, 0.0f) << tick;
    }
    last_state = state;
    last_frame = v.frame;
    last_sequence = sequence;
  }
  // Detected on the first tick the enemy's sphere reaches the soldier's box.
  ASSERT_GT(detected_at, 0);
  // (The box reaches ~26 units ahead of the origin; the enemy closes 4 units a tick.)
  EXPECT_LT(gap_then, radius + 40.0f);
  EXPECT_GT(gap_then, radius);
  // The first hit flinches (alert/attack react to shots), then the soldier flees...
  EXPECT_EQ(shot_at, shots[0]);
  EXPECT_EQ(fled_at, shots[0] + int(start_of("shot", "done")));
  // ...and the third hit kills it (flee has no death of its own: the fallback), on that tick.
  EXPECT_EQ(died_at, shots[2]);
  EXPECT_EQ(hits, 3);
  const auto v = s.v();
  EXPECT_EQ(v.state, "death");
  EXPECT_TRUE(v.ended);
  EXPECT_EQ(v.sequence, "death");
}

}  // namespace
}  // namespace guff::test
