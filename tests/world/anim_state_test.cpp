// The replicated animation state (guff/world/anim_state.h): sample_local_pose of World::anim_state
// is the World's pose bit for bit (the tick's and every observer's), the freeze chains rebuild the
// frozen side, a restored world carries the frozen pose, the prediction is the World's tick when
// no transition starts, nothing allocates after warm-up, and bad states are refused.
#include "guff/world/anim_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <optional>

#include "guff/rig/clip.h"
#include "support/alloc_counter.h"
#include "world/anim_state_demo.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

bool same_pose(std::span<const Transform> a, std::span<const Transform> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Transform)) == 0;
}

TEST(AnimState, TickPoseIsSampleLocalPoseOverTheDemoMinute) {
  DemoMinute demo;
  const auto type = soldier_type();
  world::AnimScratch scratch;
  std::vector<Transform> pose(size_t(type->num_joints()));
  size_t checked = 0, frozen = 0, chained = 0;
  while (demo.step()) {
    for (world::CharacterId id : demo.ids) {
      const world::CharacterView v = demo.w.view(id);
      if (v.type == nullptr) continue;
      world::AnimState s;
      ASSERT_TRUE(demo.w.anim_state(id, 0.0, s));
      EXPECT_TRUE(world::valid_anim_state(type->sequences(), s));
      EXPECT_TRUE(world::canonical_anim_state(s));
      ASSERT_TRUE(world::sample_local_pose(*type, s, pose, scratch));
      ASSERT_TRUE(same_pose(pose, v.local)) << "tick " << demo.w.tick_count() << " character " << id;
      ++checked;
      frozen += s.core.frozen;
      chained += s.core.frozen && s.freeze_depth > 0;
    }
  }
  // The script went everywhere the soldier can go.
  for (const auto& st : type->fsm().states()) EXPECT_TRUE(demo.states.count(st.name)) << st.name;
  for (const auto& t : DemoMinute::configured())
    EXPECT_TRUE(demo.changes.count(t)) << "transition " << t.first << " -> " << t.second << " never happened";
  EXPECT_GE(demo.deepest_freeze, 2);
  EXPECT_GE(demo.deaths, 3);
  EXPECT_GT(frozen, 0u);
  EXPECT_EQ(frozen, chained);  // a live world always knows its chains
  EXPECT_GT(checked, 6u * 3500u);
}

// Observers at other rates than fps_ref sample up to a frame back: the state's `back` does it.
TEST(AnimState, ObservedPoseIsSampleObserved) {
  DemoMinute demo;
  const auto type = soldier_type();
  world::AnimScratch scratch;
  world::ObserveScratch observe;
  std::vector<Transform> pose(size_t(type->num_joints())), observed(pose.size());
  size_t back = 0, frozen_back = 0;
  while (demo.step()) {
    for (double fps : {20.0, 24.0, 30.0, 45.0, 60.0, 90.0})
      for (world::CharacterId id : demo.ids) {
        world::AnimState s;
        if (!demo.w.anim_state(id, fps, s)) continue;
        ASSERT_TRUE(demo.w.sample_observed(id, fps, observe, observed));
        ASSERT_TRUE(world::sample_local_pose(*type, s, pose, scratch));
        ASSERT_TRUE(same_pose(pose, observed)) << "tick " << demo.w.tick_count() << " fps " << fps;
        back += s.back > 0.0;
        frozen_back += s.back > 0.0 && s.core.frozen;
      }
  }
  EXPECT_GT(back, 1000u);
  EXPECT_GT(frozen_back, 0u);
}

// advance_anim_state replays the World's tick: it misses exactly the ticks where a blend starts.
TEST(AnimState, PredictionIsTheTickWhenNoTransitionStarts) {
  DemoMinute demo;
  const auto type = soldier_type();
  const auto seqs = type->sequences();
  std::vector<std::optional<world::AnimState>> last(demo.ids.size());
  std::vector<world::CharacterId> last_id(demo.ids.size());
  size_t hits = 0, misses = 0, frozen_hits = 0, blend_hits = 0;
  while (demo.step()) {
    for (size_t i = 0; i < demo.ids.size(); ++i) {
      world::AnimState s;
      if (!demo.w.anim_state(demo.ids[i], 0.0, s)) continue;
      if (last[i] && last_id[i] == demo.ids[i]) {
        const world::AnimState p = world::advance_anim_state(seqs, *last[i], 1);
        if (world::same_anim_state(p, s)) {
          ++hits;
          frozen_hits += s.core.frozen;
          blend_hits += s.core.blending;
        } else {
          ++misses;
          // Only a blend that began in this tick is unpredictable (its elapsed is the overshoot).
          EXPECT_TRUE(s.core.blending && s.core.elapsed < s.step) << "tick " << demo.w.tick_count();
        }
      }
      last[i] = s;
      last_id[i] = demo.ids[i];
    }
  }
  EXPECT_GT(misses, 20u);
  EXPECT_GT(hits, 50u * misses);
  EXPECT_GT(frozen_hits, 0u);
  EXPECT_GT(blend_hits, 100u);
}

// A restored world has no chains: its frozen sides travel as poses, and sample the same.
TEST(AnimState, RestoredWorldCarriesTheFrozenPose) {
  DemoMinute demo;
  const auto type = soldier_type();
  world::CharacterId frozen_id = world::kNoId;
  while (frozen_id == world::kNoId && demo.step())
    for (world::CharacterId id : demo.ids) {
      world::AnimState s;
      if (demo.w.anim_state(id, 0.0, s) && s.core.frozen) frozen_id = id;
    }
  ASSERT_NE(frozen_id, world::kNoId);
  world::World restored;
  ASSERT_TRUE(restored.add_type(type).ok());
  ASSERT_TRUE(restored.load_snapshot_bytes(demo.w.save_snapshot_bytes()).ok());
  world::AnimState s;
  ASSERT_TRUE(restored.anim_state(frozen_id, 0.0, s));
  ASSERT_TRUE(s.core.frozen);
  EXPECT_EQ(s.freeze_depth, 0);
  EXPECT_EQ(s.frozen_pose.size(), size_t(type->num_joints()));
  world::AnimScratch scratch;
  std::vector<Transform> pose(size_t(type->num_joints()));
  ASSERT_TRUE(world::sample_local_pose(*type, s, pose, scratch));
  EXPECT_TRUE(same_pose(pose, restored.view(frozen_id).local));
  // Both worlds tick on; the restored one's states sample its poses (chains again after the next
  // interruptions, poses while it does not know them).
  for (int t = 0; t < 600; ++t) {
    restored.tick(DemoMinute::kTick);
    demo.w.tick(DemoMinute::kTick);
    for (world::CharacterId id : demo.ids) {
      world::AnimState r;
      if (!restored.anim_state(id, 0.0, r)) continue;
      ASSERT_TRUE(world::sample_local_pose(*type, r, pose, scratch));
      ASSERT_TRUE(same_pose(pose, restored.view(id).local)) << "tick " << t;
      ASSERT_TRUE(same_pose(pose, demo.w.view(id).local)) << "tick " << t;
    }
  }
}

// Interruptions every few ticks: the chain grows to kMaxFreezeDepth, then the state carries the
// pose; both sample the World's pose.
TEST(AnimState, ChainsLongerThanTheLimitCarryThePose) {
  world::World w;
  const auto type = soldier_type();
  ASSERT_TRUE(w.add_type(type).ok());
  const auto id = w.spawn("soldier");
  ASSERT_TRUE(id.ok());
  for (int t = 0; t < 30; ++t) w.tick(DemoMinute::kTick);
  world::AnimScratch scratch;
  std::vector<Transform> pose(size_t(type->num_joints()));
  std::vector<int> depths;
  const char* states[] = {"alert", "flee", "patrol", "idle", "attack", "alert", "flee", "idle"};
  for (const char* state : states) {
    ASSERT_TRUE(w.force_state(*id, state));
    for (int t = 0; t < 2; ++t) {
      w.tick(DemoMinute::kTick);
      world::AnimState s;
      ASSERT_TRUE(w.anim_state(*id, 0.0, s));
      ASSERT_TRUE(world::sample_local_pose(*type, s, pose, scratch));
      ASSERT_TRUE(same_pose(pose, w.view(*id).local)) << state;
      if (t == 0) depths.push_back(s.core.frozen ? s.freeze_depth : -1);
    }
  }
  // The first forced change blends from a still pose; each later one interrupts the blend before.
  EXPECT_EQ(depths, (std::vector<int>{-1, 1, 2, 3, 4, 0, 0, 0}));
}

TEST(AnimState, NoAllocationAfterWarmUp) {
  DemoMinute demo;
  const auto type = soldier_type();
  world::AnimScratch scratch;
  std::vector<Transform> pose(size_t(type->num_joints()));
  const auto sample_all = [&](size_t& frozen) {
    for (world::CharacterId id : demo.ids) {
      world::AnimState s;
      if (!demo.w.anim_state(id, 30.0, s)) continue;
      frozen += s.core.frozen;
      EXPECT_TRUE(world::sample_local_pose(*type, s, pose, scratch));
      (void)world::advance_anim_state(type->sequences(), s, 2);
    }
  };
  size_t frozen = 0;
  for (int t = 0; t < 60; ++t) {
    demo.step();
    sample_all(frozen);
  }
  scratch.pose.resize(3 * pose.size());  // the largest a chain needs
  size_t count = 0;
  {
    AllocationCounter counter;
    for (int t = 0; t < 2400; ++t) {
      demo.w.tick(DemoMinute::kTick);
      sample_all(frozen);
    }
    count = counter.count();
  }
  EXPECT_EQ(count, 0u);
  // The counter does count here.
  AllocationCounter control;
  auto* volatile leak = new std::vector<Transform>(4);
  EXPECT_GT(control.count(), 0u);
  delete leak;
}

TEST(AnimState, BadStatesAreRefused) {
  const auto type = soldier_type();
  const auto seqs = type->sequences();
  world::World w;
  ASSERT_TRUE(w.add_type(type).ok());
  const auto id = w.spawn("soldier");
  ASSERT_TRUE(id.ok());
  world::AnimState good;
  ASSERT_TRUE(w.anim_state(*id, 0.0, good));
  world::AnimScratch scratch;
  std::vector<Transform> pose(size_t(type->num_joints()));
  ASSERT_TRUE(world::sample_local_pose(*type, good, pose, scratch));
  std::vector<Transform> small(pose.size() - 1);
  EXPECT_FALSE(world::sample_local_pose(*type, good, small, scratch));
  EXPECT_FALSE(w.anim_state(*id + 1, 0.0, good));

  const auto refused = [&](auto change, const char* what) {
    world::AnimState s = good;
    change(s);
    EXPECT_FALSE(world::valid_anim_state(seqs, s)) << what;
    EXPECT_FALSE(world::sample_local_pose(*type, s, pose, scratch)) << what;
  };
  refused([&](world::AnimState& s) { s.core.current.sequence = int32_t(seqs.size()); }, "sequence out of range");
  refused([](world::AnimState& s) { s.core.current.sequence = -1; }, "no sequence");
  refused([](world::AnimState& s) { s.core.current.frame = std::nan(""); }, "NaN frame");
  refused([](world::AnimState& s) { s.back = -1.0; }, "negative back");
  refused([](world::AnimState& s) { s.step = INFINITY; }, "infinite step");
  refused([](world::AnimState& s) { s.core.frozen = true; }, "frozen without blending");
  refused(
      [](world::AnimState& s) {
        s.core.blending = true;
        s.core.following.sequence = 0;
        s.core.frozen = true;
      },
      "frozen without a frozen side");
  refused(
      [&](world::AnimState& s) {
        s.core.blending = true;
        s.core.following.sequence = 0;
        s.core.frozen = true;
        s.frozen_pose = std::span<const Transform>(pose).first(pose.size() - 1);
      },
      "frozen pose too short");
  refused(
      [](world::AnimState& s) {
        s.core.blending = true;
        s.core.following.sequence = 0;
        s.core.frozen = true;
        s.freeze_depth = 1;
        s.freeze[0] = s.core;  // a frozen last level: nothing under it
      },
      "chain without an end");
  refused(
      [](world::AnimState& s) {
        s.core.blending = true;
        s.core.following.sequence = 0;
        s.core.blend_frames = -1;
      },
      "negative blend");
  // A state the World could not make is still evaluable when valid, but not canonical.
  world::AnimState odd = good;
  odd.core.elapsed = 2.0;
  EXPECT_TRUE(world::valid_anim_state(seqs, odd));
  EXPECT_FALSE(world::canonical_anim_state(odd));
}

}  // namespace
}  // namespace guff::test
