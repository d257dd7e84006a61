// The World: determinism across thread counts, zero allocations per tick on every thread,
// snapshots, observers at 30 and 60 fps, root motion, ids and frames.
#include "guff/world/world.h"

#include <gtest/gtest.h>

#include <cstring>
#include <optional>

#include "guff/playback/timing.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"
#include "world/fixtures.h"
#include "world/snapshot_bytes.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

// Keeps a buffer's stores from being optimised away.
void benchmark_escape(void* p) { asm volatile("" : : "g"(p) : "memory"); }

constexpr double kTick = 1.0 / 60.0;

// A busy world: soldiers on a grid, two enemies walking through, shots and events.
struct Busy {
  ThreadPool pool;
  world::World w;
  std::vector<world::CharacterId> ids;
  world::EntityId e1 = 0, e2 = 0;
  explicit Busy(int threads, int n = 96) : pool(threads), w({}, &pool) {
    EXPECT_TRUE(w.add_type(soldier_type()).ok());
    for (int i = 0; i < n; ++i) {
      world::SpawnParams p;
      p.position = Vec3(float(i % 12) * 150.0f, float(i / 12) * 150.0f, 0.0f);
      p.heading = 0.37f * float(i);
      p.state = (i % 3 == 0) ? "patrol" : "idle";
      ids.push_back(*w.spawn("soldier", p));
    }
    e1 = w.add_entity(world::EntityKind::kEnemy, Vec3(-600.0f, 300.0f, 40.0f));
    e2 = w.add_entity(world::EntityKind::kPlayer, Vec3(2400.0f, 900.0f, 40.0f));
  }
  void step(int tick) {
    w.move_entity(e1, Vec3(-600.0f + 5.0f * float(tick), 300.0f, 40.0f));
    w.move_entity(e2, Vec3(2400.0f - 3.0f * float(tick), 900.0f, 40.0f));
    if (tick % 17 == 0) w.fire(world::Shot{e1, Vec3(-600.0f + 5.0f * float(tick), 300.0f, 40.0f), Vec3(1, 0.05f, 0)});
    if (tick % 29 == 0) w.damage(ids[size_t(tick) % ids.size()]);
    if (tick % 41 == 0) w.force_state(ids[size_t(tick * 7) % ids.size()], "flee");
    w.tick(kTick);
  }
};

TEST(WorldTick, DeterministicWhateverTheThreadCount) {
  Busy one(1), four(4);
  EXPECT_EQ(four.w.threads(), 4);
  for (int tick = 1; tick <= 240; ++tick) {
    one.step(tick);
    four.step(tick);
    if (tick % 20 != 0) continue;
    for (size_t i = 0; i < one.ids.size(); ++i) {
      const auto a = one.w.view(one.ids[i]), b = four.w.view(four.ids[i]);
      ASSERT_EQ(a.state, b.state);
      ASSERT_EQ(a.frame, b.frame);
      ASSERT_EQ(std::memcmp(&a.world, &b.world, sizeof a.world), 0);
      ASSERT_EQ(std::memcmp(a.model.data(), b.model.data(), a.model.size_bytes()), 0) << tick << " " << i;
    }
  }
  // Something happened: not everyone is still idle.
  int changed = 0;
  for (auto id : one.ids) changed += one.w.view(id).state != "idle";
  EXPECT_GT(changed, 20);
}

struct Counters {
  std::vector<std::optional<AllocationCounter>> c{64};
  std::vector<size_t> counts = std::vector<size_t>(64, 0);
};

TEST(WorldTick, NoAllocationPerTickOnAnyThread) {
  Busy b(3);
  for (int tick = 1; tick <= 30; ++tick) b.step(tick);  // warm-up (queues reach capacity)
  Counters k;
  b.pool.run_each([](int t, void* p) { static_cast<Counters*>(p)->c[size_t(t)].emplace(); }, &k);
  for (int tick = 31; tick <= 150; ++tick) b.step(tick);
  b.pool.run_each(
      [](int t, void* p) {
        auto* kk = static_cast<Counters*>(p);
        kk->counts[size_t(t)] = kk->c[size_t(t)]->count();
      },
      &k);
  for (int t = 0; t < b.w.threads(); ++t) EXPECT_EQ(k.counts[size_t(t)], 0u) << "thread " << t;
  // And the counters do count on workers (the check can fail).
  b.pool.run_each([](int t, void* p) { static_cast<Counters*>(p)->c[size_t(t)].emplace(); }, &k);
  b.pool.run_each(
      [](int t, void* p) {
        auto* kk = static_cast<Counters*>(p);
        int* volatile leak = new int(t);  // volatile: -O3 may not elide the allocation
        kk->counts[size_t(t)] = kk->c[size_t(t)]->count();
        delete leak;
      },
      &k);
  for (int t = 0; t < b.w.threads(); ++t) EXPECT_EQ(k.counts[size_t(t)], 1u) << "thread " << t;
}

TEST(SnapshotWorld, RestoreGivesIdenticalPosesOnTheNextTicks) {
  Busy a(2);
  for (int tick = 1; tick <= 100; ++tick) a.step(tick);
  a.w.damage(a.ids[3]);  // a queued command travels with the snapshot
  const std::string path = temp_dir("snapshot") + "/world.snap";
  ASSERT_TRUE(a.w.save_snapshot(path).ok());
  Busy b(1, 5);  // a different world: other characters, to be replaced
  ASSERT_TRUE(b.w.load_snapshot(path).ok());
  b.ids = a.ids;
  b.e1 = a.e1;
  b.e2 = a.e2;
  EXPECT_EQ(b.w.tick_count(), a.w.tick_count());
  for (int tick = 101; tick <= 220; ++tick) {
    a.step(tick);
    b.step(tick);
    for (size_t i = 0; i < a.ids.size(); ++i) {
      const auto x = a.w.view(a.ids[i]), y = b.w.view(b.ids[i]);
      ASSERT_EQ(x.state, y.state) << tick;
      ASSERT_EQ(std::memcmp(x.local.data(), y.local.data(), x.local.size_bytes()), 0) << tick << " " << i;
      ASSERT_EQ(std::memcmp(&x.world, &y.world, sizeof x.world), 0);
    }
  }
  // The restored world's own snapshot restores too: a third world loaded from b's bytes ticks on
  // exactly like a.
  Busy c(1, 3);
  ASSERT_TRUE(c.w.load_snapshot_bytes(b.w.save_snapshot_bytes()).ok());
  c.ids = a.ids;
  c.e1 = a.e1;
  c.e2 = a.e2;
  for (int tick = 221; tick <= 240; ++tick) {
    a.step(tick);
    c.step(tick);
    for (size_t i = 0; i < a.ids.size(); ++i) {
      const auto x = a.w.view(a.ids[i]), y = c.w.view(c.ids[i]);
      ASSERT_EQ(x.state, y.state) << tick;
      ASSERT_EQ(std::memcmp(x.local.data(), y.local.data(), x.local.size_bytes()), 0) << tick << " " << i;
    }
  }
}

// One state, one byte string: the codec writes fields, never padding, so the bytes do not depend
// on how a world got to its state, on the thread count or on what the heap held before.
TEST(SnapshotWorld, BytesAreCanonical) {
  const auto run = [](int threads, bool dirty_heap) {
    if (dirty_heap) {
      // Leave freed memory full of 0xA5 so raw struct writes would carry it into the bytes.
      for (int i = 0; i < 64; ++i) {
        std::vector<uint8_t> junk(size_t(4096) << (i % 6), 0xA5);
        benchmark_escape(junk.data());
      }
    }
    auto b = std::make_unique<Busy>(threads, 24);
    for (int tick = 1; tick <= 90; ++tick) b->step(tick);
    b->w.damage(b->ids[5]);
    b->w.force_state(b->ids[7], "flee");
    return b->w.save_snapshot_bytes();
  };
  const std::vector<uint8_t> clean = run(1, false);
  EXPECT_EQ(clean, run(1, true));
  EXPECT_EQ(clean, run(3, true));
  // save -> load -> save is the identity.
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  ASSERT_TRUE(w.load_snapshot_bytes(clean).ok());
  EXPECT_EQ(w.save_snapshot_bytes(), clean);
}

// Every prefix of a snapshot is rejected with a message, and so is every single-byte change that
// makes a record impossible; none of them may crash or read out of bounds (the asan preset runs
// this too).
TEST(SnapshotWorld, EveryTruncationAndDamageIsRejectedCleanly) {
  Busy a(1, 2);
  for (int tick = 1; tick <= 40; ++tick) a.step(tick);
  a.w.damage(a.ids[0]);
  const auto bytes = a.w.save_snapshot_bytes();
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  for (size_t n = 0; n < bytes.size(); n += (n < 256 ? 1 : 97)) {
    const auto r = w.load_snapshot_bytes(std::span(bytes.data(), n));
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_FALSE(r.error().message.empty());
  }
  // Flip each byte of the header and the first records: either a valid world (the byte was a
  // free value such as a position) or an error; the world stays usable either way. On the version
  // 3 form (no checksum) this exercises the record checks; version 4's checksums reject every flip.
  const auto v3 = as_version3(bytes);
  int rejected = 0, rejected_v4 = 0;
  const size_t flips = std::min<size_t>(bytes.size(), 1200);
  for (size_t i = 0; i < flips; ++i) {
    auto damaged = v3;
    damaged[i] ^= 0xFF;
    if (!w.load_snapshot_bytes(damaged).ok()) ++rejected;
    auto damaged_v4 = bytes;
    damaged_v4[i] ^= 0xFF;
    if (!w.load_snapshot_bytes(damaged_v4).ok()) ++rejected_v4;
    w.tick(kTick);
  }
  EXPECT_GT(rejected, 100);
  EXPECT_EQ(rejected_v4, static_cast<int>(flips));
  // The world is still usable and the original still loads, in either form.
  EXPECT_TRUE(w.load_snapshot_bytes(bytes).ok());
  EXPECT_TRUE(w.load_snapshot_bytes(v3).ok());
}

TEST(SnapshotWorld, RejectsDamagedFiles) {
  Busy a(1, 4);
  auto bytes = a.w.save_snapshot_bytes();
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  EXPECT_TRUE(w.load_snapshot_bytes(bytes).ok());
  auto truncated = bytes;
  truncated.resize(bytes.size() / 2);
  EXPECT_FALSE(w.load_snapshot_bytes(truncated).ok());
  auto bad_magic = bytes;
  bad_magic[0] = 'X';
  EXPECT_FALSE(w.load_snapshot_bytes(bad_magic).ok());
  world::World empty;  // the type is not registered
  EXPECT_FALSE(empty.load_snapshot_bytes(bytes).ok());
  EXPECT_FALSE(w.load_snapshot("/nonexistent/dir/x.snap").ok());
}

TEST(WorldObservers, ThirtyAndSixtyFpsSeeTheSameEndAtTheSameTime) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  world::SpawnParams p;
  p.state = "death";  // death plays once and holds: it has an end to see
  const auto id = *w.spawn("soldier", p);
  const auto& type = *soldier_type();
  const size_t nj = size_t(type.num_joints());
  struct Seen {
    int tick;
    double clock;
    std::vector<Transform> pose;
    bool ended;
  };
  std::vector<Seen> s30, s60;
  const playback::ObserverClock o30(30.0, 60.0), o60(60.0, 60.0);
  int64_t last30 = -1, last60 = -1;
  std::vector<Transform> pose(nj);
  world::ObserveScratch scratch;
  // Between its frames (odd ticks) the 30 fps observer keeps showing its last frame, bit for bit,
  // while the tick's own pose moves on (counted, so the comparison is not between equal poses).
  int held_ticks = 0, held_while_moving = 0;
  world::ObservedInfo info;
  for (int tick = 0; tick <= 120; ++tick) {
    if (tick > 0) w.tick(kTick);
    const auto v = w.view(id);
    if (o60.due(v.clock, last60)) {
      ASSERT_TRUE(w.sample_observed(id, 60.0, scratch, pose, {}, &info));
      EXPECT_DOUBLE_EQ(info.clock, v.clock) << tick;
      EXPECT_DOUBLE_EQ(info.factor, 1.0);
      s60.push_back({tick, v.clock, pose, v.ended});
    }
    if (o30.due(v.clock, last30)) {
      ASSERT_TRUE(w.sample_observed(id, 30.0, scratch, pose, {}, &info));
      EXPECT_DOUBLE_EQ(info.clock, v.clock) << tick;
      EXPECT_EQ(info.observer_frame, int64_t(s30.size())) << tick;
      s30.push_back({tick, v.clock, pose, v.ended});
    } else {
      ASSERT_FALSE(s30.empty()) << tick;
      ASSERT_TRUE(w.sample_observed(id, 30.0, scratch, pose, {}, &info));
      ++held_ticks;
      EXPECT_EQ(std::memcmp(pose.data(), s30.back().pose.data(), nj * sizeof(Transform)), 0) << "tick " << tick;
      EXPECT_DOUBLE_EQ(info.clock, s30.back().clock) << tick;
      EXPECT_EQ(info.observer_frame, int64_t(s30.size()) - 1) << tick;
      EXPECT_DOUBLE_EQ(info.factor, 0.5);
      if (std::memcmp(pose.data(), s60.back().pose.data(), nj * sizeof(Transform)) != 0) ++held_while_moving;
    }
  }
  EXPECT_EQ(held_ticks, 60);
  EXPECT_GT(held_while_moving, 10) << "the death animation should still move on most odd ticks before it ends";
  ASSERT_EQ(s60.size(), 121u);
  ASSERT_EQ(s30.size(), 61u);  // half the frames
  // Aligned with every second frame of the 60 fps observer, pose for pose.
  for (size_t i = 0; i < s30.size(); ++i) {
    EXPECT_EQ(s30[i].tick, s60[2 * i].tick);
    EXPECT_EQ(std::memcmp(s30[i].pose.data(), s60[2 * i].pose.data(), nj * sizeof(Transform)), 0) << i;
  }
  // The same end at the same wall-clock moment.
  const auto end_tick = [](const std::vector<Seen>& s) {
    for (const Seen& x : s)
      if (x.ended) return x.tick;
    return -1;
  };
  EXPECT_EQ(end_tick(s30), end_tick(s60));
  EXPECT_EQ(end_tick(s60), int(type.sequences()[size_t(type.find_sequence("death"))].length()));
  // One tick past the last frame the 30 fps observer keeps showing that frame (quantised clock):
  // the very pose it saw at tick 120, bit for bit, and the frame's clock and grid index.
  w.tick(kTick);
  ASSERT_DOUBLE_EQ(w.view(id).clock, 121.0);
  std::vector<Transform> held(nj);
  ASSERT_TRUE(w.sample_observed(id, 30.0, scratch, held, {}, &info));
  ASSERT_EQ(s30.back().tick, 120);
  EXPECT_EQ(std::memcmp(held.data(), s30.back().pose.data(), nj * sizeof(Transform)), 0);
  EXPECT_DOUBLE_EQ(info.clock, 120.0);
  EXPECT_DOUBLE_EQ(info.clock, s30.back().clock);
  EXPECT_EQ(info.observer_frame, 60);
  EXPECT_DOUBLE_EQ(info.factor, 0.5);
}

TEST(WorldObservers, ThirtyHertzWorldMatchesEverySecondSixtyHertzTick) {
  world::World w30, w60;
  ASSERT_TRUE(w30.add_type(soldier_type()).ok());
  ASSERT_TRUE(w60.add_type(soldier_type()).ok());
  const auto a = *w30.spawn("soldier"), b = *w60.spawn("soldier");
  for (int i = 1; i <= 200; ++i) {
    w60.tick(kTick);
    if (i % 2 == 0) {
      w30.tick(2.0 * kTick);
      ASSERT_EQ(w30.view(a).state, w60.view(b).state) << i;
      ASSERT_DOUBLE_EQ(w30.view(a).frame, w60.view(b).frame) << i;
      ASSERT_LT(max_joint_distance(w30.view(a).model, w60.view(b).model), 1e-4f) << i;
    }
  }
}

TEST(WorldRootMotion, WalkMovesTheCharacterAndKeepsTheRootInPlace) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  world::SpawnParams p;
  p.state = "patrol";
  p.heading = 1.5707963f;  // facing +Y
  const auto id = *w.spawn("soldier", p);
  const auto& walk = soldier_type()->sequences()[size_t(soldier_type()->find_sequence("walk"))];
  ASSERT_TRUE(walk.root_motion());
  float last_y = 0.0f, min_step = 1e9f, max_step = 0.0f;
  for (int i = 1; i <= 50; ++i) {  // walk alone (before its transition to idle)
    w.tick(kTick);
    const auto v = w.view(id);
    EXPECT_EQ(v.local[0].translation, Vec3(0.0f)) << i;  // the pose keeps the root in place
    const float step = v.world.translation.y - last_y;
    if (i > 1) {
      min_step = std::min(min_step, step);
      max_step = std::max(max_step, step);
    }
    last_y = v.world.translation.y;
  }
  // ~60 units/s = 1 unit per tick along the heading, with no jump anywhere.
  EXPECT_NEAR(last_y, 50.0f * walk.total_delta().x / float(walk.length()), 3.0f);
  EXPECT_GT(min_step, 0.0f);
  EXPECT_LT(max_step, 3.0f);
  EXPECT_NEAR(w.view(id).world.translation.x, 0.0f, 0.5f);
}

TEST(WorldRootMotion, WrapAddsOneTotalDelta) {
  // A cycling chain clip with root motion: the character's travel over several cycles is exact.
  ChainBuilder b;
  b.sequence("go", chain_anim(5, 4.0f, 0.0f), {3, 3, 3, 3}, true, true);  // 16 units per 16 frames
  b.state("walk", {"go"});
  world::World w;
  ASSERT_TRUE(w.add_type(b.build()).ok());
  const auto id = *w.spawn("chain");
  for (int i = 0; i < 40; ++i) w.tick(kTick);
  EXPECT_NEAR(w.view(id).world.translation.x, 40.0f, 1e-3f);
  // Without root motion the pose's root carries it instead, snapping back each cycle.
  ChainBuilder c;
  c.sequence("go", chain_anim(5, 4.0f, 0.0f), {3, 3, 3, 3}, true, false);
  c.state("walk", {"go"});
  world::World w2;
  ASSERT_TRUE(w2.add_type(c.build()).ok());
  const auto id2 = *w2.spawn("chain");
  for (int i = 0; i < 40; ++i) w2.tick(kTick);
  EXPECT_EQ(w2.view(id2).world.translation, Vec3(0.0f));
  EXPECT_NEAR(w2.view(id2).local[0].translation.x, 8.0f, 1e-3f);  // frame 40 - 32
}

TEST(WorldApi, IdsSpawnDespawnFramesAndErrors) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  EXPECT_FALSE(w.spawn("nobody").ok());
  world::SpawnParams bad;
  bad.state = "dancing";
  EXPECT_FALSE(w.spawn("soldier", bad).ok());
  const auto a = *w.spawn("soldier"), b = *w.spawn("soldier"), c = *w.spawn("soldier");
  EXPECT_TRUE(w.despawn(a));
  EXPECT_FALSE(w.despawn(a));
  EXPECT_FALSE(w.contains(a));
  EXPECT_EQ(w.view(a).type, nullptr);
  const auto d = *w.spawn("soldier");
  EXPECT_NE(d, a);  // a's slot is reused under a new generation (world.h): a stays unknown
  EXPECT_FALSE(w.contains(a));
  EXPECT_NE(d, c);
  w.tick(kTick);
  EXPECT_EQ(w.num_characters(), 3u);
  world::WorldFrame frame;
  w.copy_frame(frame);
  ASSERT_EQ(frame.characters.size(), 3u);
  for (const auto& ch : frame.characters) {
    const auto v = w.view(ch.id);
    EXPECT_EQ(std::memcmp(frame.local.data() + ch.offset, v.local.data(), v.local.size_bytes()), 0);
    EXPECT_EQ(ch.joints, 77u);
  }
  EXPECT_TRUE(w.contains(b));
  EXPECT_FALSE(w.damage(a));
  EXPECT_FALSE(w.move_entity(12345, Vec3(0.0f)));
}

// Issue 13 (2): fire() returned true for any shooter, so an unknown one still shot. Now it
// queues nothing: the shot neither hits nor appears in shot_results().
TEST(WorldApi, FireFromAnUnknownShooterQueuesNothing) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  const auto target = *w.spawn("soldier");
  w.tick(kTick);
  const Vec3 centre = transform_point(w.view(target).world, w.view(target).bounds.centre());
  const Vec3 origin = centre - Vec3(500.0f, 0.0f, 0.0f);
  EXPECT_FALSE(w.fire(world::Shot{4242, origin, Vec3(1, 0, 0)}));
  EXPECT_EQ(w.tick(kTick).hits, 0);
  EXPECT_TRUE(w.shot_results().empty());
  const auto enemy = w.add_entity(world::EntityKind::kEnemy, origin);
  EXPECT_TRUE(w.fire(world::Shot{enemy, origin, Vec3(1, 0, 0)}));
  EXPECT_TRUE(w.fire(world::Shot{world::kNoId, origin, Vec3(1, 0, 0)}));  // by nobody: allowed in the runtime
  EXPECT_EQ(w.tick(kTick).hits, 2);
  ASSERT_EQ(w.shot_results().size(), 2u);
  EXPECT_EQ(w.shot_results()[0].shooter, enemy);
  EXPECT_EQ(w.shot_results()[0].hit, target);
  ASSERT_TRUE(w.remove_entity(enemy));
  EXPECT_FALSE(w.fire(world::Shot{enemy, origin, Vec3(1, 0, 0)}));
}

}  // namespace
}  // namespace guff::test
