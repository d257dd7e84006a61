// Character ids are generational slots (world.h "Character ids"): stale ids are unknown
// everywhere, slots are reused first in first out, memory is bounded by the peak live count over
// millions of spawns, and snapshots (version 3) carry the slot table so a restored world hands out
// the same ids; version 2 snapshots still load when their ids map exactly.
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "guff/world/world.h"
#include "runtime/src/world/slot_table.h"
#include "support/alloc_counter.h"
#include "world/fixtures.h"
#include "world/snapshot_bytes.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

using world::CharacterId;
using world::SlotTable;

constexpr double kTick = 1.0 / 60.0;

// The lightest character type: the 4-joint chain with a two-keyframe cycling clip.
std::shared_ptr<const world::CharacterType> light_type() {
  static const auto t = [] {
    ChainBuilder b;
    b.sequence("go", chain_anim(2, 1.0f, 0.1f), {1}, true);
    b.state("idle", {"go"});
    return b.build();
  }();
  return t;
}

// ---- the slot table alone -------------------------------------------------------------------------

TEST(WorldIds, LayoutGenerationAboveSlot) {
  static_assert(world::kCharacterSlotBits == 20 && world::kCharacterGenerations == 4096);
  static_assert(world::kMaxCharacters == 1048575);
  static_assert(SlotTable::make_id(5, 3) == (3u << 20 | 5u));
  static_assert(world::character_slot(3u << 20 | 5u) == 5 && world::character_generation(3u << 20 | 5u) == 3);
  SlotTable t;
  // Slot 0 is never handed out: the first ids are 1, 2, 3 (generation 0), as before reuse existed.
  EXPECT_EQ(t.acquire(0, 0), 1u);
  EXPECT_EQ(t.acquire(0, 1), 2u);
  EXPECT_EQ(t.acquire(0, 2), 3u);
  EXPECT_EQ(t.find(world::kNoId), nullptr);
  EXPECT_EQ(t.find(4), nullptr);  // never handed out
}

TEST(WorldIds, SlotsAreReusedFirstInFirstOutUnderANewGeneration) {
  SlotTable t;
  std::vector<CharacterId> ids;
  for (int i = 0; i < 4; ++i) ids.push_back(t.acquire(0, i));
  t.release(ids[2]);
  t.release(ids[0]);
  t.release(ids[3]);
  EXPECT_EQ(t.free_count(), 3u);
  for (int i : {0, 2, 3}) EXPECT_EQ(t.find(ids[size_t(i)]), nullptr) << i;
  ASSERT_NE(t.find(ids[1]), nullptr);
  // Oldest free slot first: 3, then 1, then 4, each one generation up.
  EXPECT_EQ(t.acquire(0, 0), SlotTable::make_id(3, 1));
  EXPECT_EQ(t.acquire(0, 1), SlotTable::make_id(1, 1));
  EXPECT_EQ(t.acquire(0, 2), SlotTable::make_id(4, 1));
  EXPECT_EQ(t.acquire(0, 3), 5u);  // none free: a new slot
  EXPECT_EQ(t.size(), 6u);         // peak live 5, plus slot 0
  // The old ids stay stale although their slots are live again.
  for (int i : {0, 2, 3}) EXPECT_EQ(t.find(ids[size_t(i)]), nullptr) << i;
}

TEST(WorldIds, LiveCountIsBoundedAndReleaseMakesRoom) {
  SlotTable t(4);  // slots 1..3
  const CharacterId a = t.acquire(0, 0);
  EXPECT_NE(t.acquire(0, 1), world::kNoId);
  EXPECT_NE(t.acquire(0, 2), world::kNoId);
  EXPECT_EQ(t.acquire(0, 3), world::kNoId);  // full
  EXPECT_EQ(t.size(), 4u);
  t.release(a);
  EXPECT_EQ(t.acquire(0, 3), SlotTable::make_id(1, 1));
}

// The documented wrap: after kCharacterGenerations reuses of one slot an old id names the slot's
// occupant again.
TEST(WorldIds, GenerationsWrapAfter4096ReusesOfASlot) {
  SlotTable t;
  const CharacterId first = t.acquire(0, 0);
  CharacterId id = first;
  for (uint32_t g = 1; g < world::kCharacterGenerations; ++g) {
    t.release(id);
    id = t.acquire(0, 0);
    ASSERT_EQ(id, SlotTable::make_id(1, g));
    ASSERT_EQ(t.find(first), nullptr);
  }
  t.release(id);
  EXPECT_EQ(t.acquire(0, 0), first);  // generation 4096 = 0 again
  EXPECT_EQ(t.size(), 2u);
}

#if GUFF_ASSERT_MODE == 2
TEST(WorldIds, ReleasingADeadIdIsABrokenContract) {
  SlotTable t;
  const CharacterId a = t.acquire(0, 0);
  t.release(a);
  try {
    t.release(a);
    FAIL() << "no assertion";
  } catch (const AssertionError& e) {
    EXPECT_NE(std::string(e.what()).find("slot != nullptr"), std::string::npos) << e.what();
  }
}
#endif

// ---- the World ------------------------------------------------------------------------------------

// A stale id is unknown to every call that takes an id.
void expect_unknown(world::World& w, CharacterId id) {
  EXPECT_FALSE(w.contains(id)) << id;
  EXPECT_EQ(w.view(id).type, nullptr) << id;
  EXPECT_FALSE(w.despawn(id)) << id;
  EXPECT_FALSE(w.damage(id)) << id;
  EXPECT_FALSE(w.send_event(id, "shot")) << id;
  EXPECT_FALSE(w.force_state(id, "idle")) << id;
  EXPECT_FALSE(w.set_transform(id, Vec3(1.0f), 0.0f)) << id;
  world::ObserveScratch scratch;
  std::vector<Transform> pose(256);
  EXPECT_FALSE(w.sample_observed(id, 60.0, scratch, pose)) << id;
}

TEST(WorldIds, StaleIdsAreUnknownEverywhereAndFreshOnesWork) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  const CharacterId a = *w.spawn("soldier"), b = *w.spawn("soldier");
  ASSERT_TRUE(w.despawn(a));
  const CharacterId c = *w.spawn("soldier");  // a's slot, next generation
  EXPECT_EQ(world::character_slot(c), world::character_slot(a));
  EXPECT_NE(c, a);
  expect_unknown(w, a);
  EXPECT_TRUE(w.contains(b));
  EXPECT_TRUE(w.contains(c));
  EXPECT_EQ(w.view(c).id, c);
  EXPECT_TRUE(w.damage(c));
  std::vector<CharacterId> ids;
  w.character_ids(ids);
  EXPECT_EQ(ids, (std::vector<CharacterId>{b, c}));
}

// A command queued for a character that is despawned before the tick must not reach the
// character that takes its slot.
TEST(WorldIds, QueuedCommandsForADespawnedIdDoNotReachTheSlotsNextOccupant) {
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  const CharacterId a = *w.spawn("soldier");
  const int life = w.view(a).life;
  ASSERT_GT(life, 0);
  ASSERT_TRUE(w.damage(a, 3));
  ASSERT_TRUE(w.set_transform(a, Vec3(500.0f, 0.0f, 0.0f), 1.0f));
  ASSERT_TRUE(w.force_state(a, "flee"));
  ASSERT_TRUE(w.despawn(a));
  const CharacterId b = *w.spawn("soldier");
  ASSERT_EQ(world::character_slot(b), world::character_slot(a));
  w.tick(kTick);
  const auto v = w.view(b);
  EXPECT_EQ(v.life, life);
  EXPECT_EQ(v.state, "idle");
  EXPECT_EQ(v.world.translation, Vec3(0.0f));
  // And the control: the same commands for b itself do land.
  ASSERT_TRUE(w.damage(b, 1));
  w.tick(kTick);
  EXPECT_LT(w.view(b).life, life);
}

// Ten million spawn/despawn cycles: no spawn limit, memory bounded by the peak live count (after
// warm-up the world allocates nothing at all, so neither the slot table nor the pools grow), the
// id just despawned is unknown and its slot's new occupant works.
TEST(WorldIds, TenMillionSpawnDespawnCyclesInBoundedMemory) {
  constexpr int kLive = 64;
  constexpr int kCycles = 10'000'000;
  world::World w;
  ASSERT_TRUE(w.add_type(light_type()).ok());
  CharacterId ring[kLive];
  for (CharacterId& id : ring) id = *w.spawn("chain");
  // Warm-up: one full turn of the ring (the free list and every vector reach their peak).
  for (int i = 0; i < kLive; ++i) {
    ASSERT_TRUE(w.despawn(ring[i]));
    ring[i] = *w.spawn("chain");
  }
  w.tick(kTick);
  const AllocationCounter counter;
  int failures = 0;
  CharacterId last_stale = world::kNoId;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    CharacterId& slot = ring[cycle % kLive];
    const CharacterId stale = slot;
    failures += !w.despawn(stale);
    auto fresh = w.spawn("chain");
    if (!fresh.ok()) {
      ++failures;
      break;
    }
    slot = *fresh;
    // FIFO with one free slot: the fresh id takes the stale one's slot, one generation up.
    failures += world::character_slot(slot) != world::character_slot(stale);
    failures += w.contains(stale) || w.despawn(stale) || w.view(stale).type != nullptr;
    failures += !w.contains(slot) || w.view(slot).id != slot;
    last_stale = stale;
    if (cycle % 1'000'000 == 0) w.tick(kTick);
  }
  const size_t allocations = counter.count();
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(allocations, 0u) << "the world grew during spawn/despawn churn";
  EXPECT_EQ(w.num_characters(), size_t(kLive));
  // Every slot was reused ~156,000 times, so the generations wrapped (4096) many times over, and
  // the slots are still those of the first kLive spawns.
  for (const CharacterId id : ring) EXPECT_LE(world::character_slot(id), uint32_t(kLive));
  expect_unknown(w, last_stale);
  // The control: spawning past the peak does allocate (the counter can fail).
  const AllocationCounter grow;
  std::vector<CharacterId> more;
  more.reserve(kLive);
  for (int i = 0; i < kLive; ++i) more.push_back(*w.spawn("chain"));
  EXPECT_GT(grow.count(), 1u);
  EXPECT_EQ(world::character_slot(more.back()), uint32_t(2 * kLive));
}

// ---- snapshots ------------------------------------------------------------------------------------

// A world with churn: soldiers spawned and despawned so the slot table has generations above 0
// and a free list in a non-trivial order.
struct Churned {
  world::World w;
  std::vector<CharacterId> live;
  explicit Churned(int ticks = 30) {
    EXPECT_TRUE(w.add_type(soldier_type()).ok());
    std::vector<CharacterId> all;
    for (int i = 0; i < 8; ++i) {
      world::SpawnParams p;
      p.position = Vec3(float(i) * 150.0f, 0.0f, 0.0f);
      p.state = i % 2 == 0 ? "patrol" : "idle";
      all.push_back(*w.spawn("soldier", p));
    }
    for (int i : {5, 1, 6}) EXPECT_TRUE(w.despawn(all[size_t(i)]));
    all.push_back(*w.spawn("soldier"));                           // slot 6, generation 1
    for (int i : {0, 8}) EXPECT_TRUE(w.despawn(all[size_t(i)]));  // free: 2, 7, 1, 6 (gen 2)
    for (int t = 0; t < ticks; ++t) w.tick(kTick);
    w.character_ids(live);
    w.damage(live[1]);
  }
};

// The slot table occupies bytes 28.. of a version 3 snapshot: u64 count + u16 generations of slots
// 1..n, u64 count + u32 free slots (oldest first). Saved snapshots are version 4 (the same records
// in checksummed sections); the tests below read and edit their version 3 form (snapshot_bytes.h).
constexpr size_t kSlotTableAt = 8 + 4 + 8 + 8;

uint64_t read_u64(const std::vector<uint8_t>& b, size_t at) {
  uint64_t v = 0;
  for (size_t i = 0; i < 8; ++i) v |= uint64_t(b[at + i]) << (8 * i);
  return v;
}

TEST(SnapshotIds, SlotTableIsStoredAndTheRestoredWorldHandsOutTheSameIds) {
  Churned a;
  const auto bytes = a.w.save_snapshot_bytes();
  const auto v3 = as_version3(bytes);
  ASSERT_EQ(read_u64(v3, kSlotTableAt), 8u);  // slots 1..8
  const size_t free_at = kSlotTableAt + 8 + 2 * 8;
  ASSERT_EQ(read_u64(v3, free_at), 4u);
  uint32_t free_slots[4];
  std::memcpy(free_slots, v3.data() + free_at + 8, sizeof free_slots);  // little-endian host
  EXPECT_EQ(free_slots[0], 2u);
  EXPECT_EQ(free_slots[1], 7u);
  EXPECT_EQ(free_slots[2], 1u);
  EXPECT_EQ(free_slots[3], 6u);

  world::World b;
  ASSERT_TRUE(b.add_type(soldier_type()).ok());
  ASSERT_TRUE(b.load_snapshot_bytes(bytes).ok());
  EXPECT_EQ(b.save_snapshot_bytes(), bytes);  // load -> save is the identity
  std::vector<CharacterId> ids;
  b.character_ids(ids);
  EXPECT_EQ(ids, a.live);
  // Both hand out the same ids from here on, reusing the same slots in the same order, and tick
  // on bit-identically with the spawns and despawns.
  for (int round = 0; round < 6; ++round) {
    const auto x = a.w.spawn("soldier"), y = b.spawn("soldier");
    ASSERT_TRUE(x.ok() && y.ok());
    ASSERT_EQ(*x, *y) << round;
    const CharacterId expected[] = {world::SlotTable::make_id(2, 1), world::SlotTable::make_id(7, 1),
                                    world::SlotTable::make_id(1, 1), world::SlotTable::make_id(6, 2),
                                    world::SlotTable::make_id(7, 2),  // freed in round 1
                                    world::SlotTable::make_id(6, 3)};
    EXPECT_EQ(*x, expected[round]);
    if (round % 2 == 1) {
      ASSERT_TRUE(a.w.despawn(*x));
      ASSERT_TRUE(b.despawn(*y));
    }
    a.w.tick(kTick);
    b.tick(kTick);
  }
  a.w.character_ids(ids);
  std::vector<CharacterId> ids_b;
  b.character_ids(ids_b);
  ASSERT_EQ(ids, ids_b);
  for (const CharacterId id : ids) {
    const auto x = a.w.view(id), y = b.view(id);
    ASSERT_EQ(x.state, y.state);
    ASSERT_EQ(std::memcmp(x.local.data(), y.local.data(), x.local.size_bytes()), 0) << id;
  }
  EXPECT_EQ(a.w.save_snapshot_bytes(), b.save_snapshot_bytes());
}

// The truncation / corruption sweep of world_test.cpp on a snapshot whose slot table has
// generations and a free list: every prefix is rejected, every flipped byte gives an error or a
// valid world, and the world stays usable.
TEST(SnapshotIds, EveryTruncationAndDamageOfTheSlotTableIsRejectedCleanly) {
  Churned a(10);
  const auto v4 = a.w.save_snapshot_bytes();
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  for (const auto& form : {v4, as_version3(v4)})
    for (size_t n = 0; n < form.size(); n += (n < 256 ? 1 : 97)) {
      const auto r = w.load_snapshot_bytes(std::span(form.data(), n));
      ASSERT_FALSE(r.ok()) << n;
      EXPECT_FALSE(r.error().message.empty());
    }
  // The record checks, on the version 3 form (no checksum to stop an edit first).
  const auto bytes = as_version3(v4);
  int rejected = 0;
  const size_t table_end = kSlotTableAt + 8 + 2 * 8 + 8 + 4 * 4;
  for (size_t i = 0; i < std::min<size_t>(bytes.size(), 1200); ++i) {
    auto damaged = bytes;
    damaged[i] ^= 0xFF;
    const bool ok = w.load_snapshot_bytes(damaged).ok();
    rejected += !ok;
    // A flipped count, free slot or live slot's generation is caught; only the low byte of a free
    // slot's generation is a free value (the generation its next occupant gets).
    const size_t gen_at = kSlotTableAt + 8;
    const bool free_generation = i >= gen_at && i < gen_at + 16 && (i - gen_at) % 2 == 0 &&
                                 std::set<size_t>{1, 2, 6, 7}.count((i - gen_at) / 2 + 1) == 1;
    if (i >= kSlotTableAt && i < table_end && !free_generation) {
      EXPECT_FALSE(ok) << "slot table byte " << i;
    }
    w.tick(kTick);
  }
  EXPECT_GT(rejected, 100);
  EXPECT_TRUE(w.load_snapshot_bytes(bytes).ok());
  EXPECT_TRUE(w.load_snapshot_bytes(v4).ok());
}

TEST(SnapshotIds, InconsistentSlotTablesAreRejected) {
  Churned a(2);
  const auto bytes = as_version3(a.w.save_snapshot_bytes());
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  const size_t gen_at = kSlotTableAt + 8, free_at = gen_at + 2 * 8 + 8;
  const auto load = [&](const std::vector<uint8_t>& b) {
    const auto r = w.load_snapshot_bytes(b);
    return r.ok() ? std::string() : r.error().message;
  };
  auto live_freed = bytes;  // free list names a live slot (3) instead of 7
  live_freed[free_at + 4] = 3;
  EXPECT_NE(load(live_freed).find("free slot"), std::string::npos) << load(live_freed);
  auto repeated = bytes;  // slot 2 twice, 7 neither live nor free
  repeated[free_at + 4] = 2;
  EXPECT_NE(load(repeated).find("free slot"), std::string::npos);
  auto generation = bytes;  // slot 3's generation no longer matches its character's id
  generation[gen_at + 2 * 2] = 1;
  EXPECT_NE(load(generation).find("character id"), std::string::npos);
  auto wrapped = bytes;  // a generation out of range
  wrapped[gen_at + 1] = 0x10;
  EXPECT_NE(load(wrapped).find("generation"), std::string::npos);
  EXPECT_EQ(load(bytes), "");
}

// Version 2 (ids never reused) as the previous build wrote it: the v3 bytes of a world without
// reuse, with the slot table replaced by the next character id.
std::vector<uint8_t> as_version2(const std::vector<uint8_t>& v3, uint32_t next_id) {
  const uint64_t nslots = read_u64(v3, kSlotTableAt);
  const size_t free_at = kSlotTableAt + 8 + 2 * size_t(nslots);
  const size_t end = free_at + 8 + 4 * size_t(read_u64(v3, free_at));
  std::vector<uint8_t> v2(v3.begin(), v3.begin() + kSlotTableAt);
  v2[8] = 2;  // version
  for (size_t i = 0; i < 4; ++i) v2.push_back(static_cast<uint8_t>(next_id >> (8 * i)));
  v2.insert(v2.end(), v3.begin() + static_cast<std::ptrdiff_t>(end), v3.end());
  return v2;
}

TEST(SnapshotIds, Version2SnapshotsLoadWithTheirIdsUnchanged) {
  // The v2 world spawned ids 1..6 and despawned 2 and 5. Its v3 twin (ids 1..6, no reuse yet) has
  // the same records, so splicing the header gives the exact v2 bytes.
  world::World a;
  ASSERT_TRUE(a.add_type(soldier_type()).ok());
  for (int i = 0; i < 6; ++i) ASSERT_EQ(*a.spawn("soldier"), CharacterId(i + 1));
  ASSERT_TRUE(a.despawn(2));
  ASSERT_TRUE(a.despawn(5));
  for (int t = 0; t < 20; ++t) a.tick(kTick);
  const auto v2 = as_version2(as_version3(a.save_snapshot_bytes()), 7);

  world::World b;
  ASSERT_TRUE(b.add_type(soldier_type()).ok());
  ASSERT_TRUE(b.load_snapshot_bytes(v2).ok());
  std::vector<CharacterId> ids, ids_a;
  b.character_ids(ids);
  a.character_ids(ids_a);
  EXPECT_EQ(ids, ids_a);
  for (const CharacterId id : ids) {
    const auto x = a.view(id), y = b.view(id);
    ASSERT_EQ(std::memcmp(x.local.data(), y.local.data(), x.local.size_bytes()), 0) << id;
  }
  expect_unknown(b, 2);
  expect_unknown(b, 5);
  // The despawned ids' slots are reused (lowest first, generation 1), then new slots follow.
  EXPECT_EQ(*b.spawn("soldier"), world::SlotTable::make_id(2, 1));
  EXPECT_EQ(*b.spawn("soldier"), world::SlotTable::make_id(5, 1));
  EXPECT_EQ(*b.spawn("soldier"), 7u);
  expect_unknown(b, 2);
  // Saved again, it is a version 4 snapshot.
  const auto v4 = b.save_snapshot_bytes();
  EXPECT_EQ(v4[8], 4);
  world::World c;
  ASSERT_TRUE(c.add_type(soldier_type()).ok());
  EXPECT_TRUE(c.load_snapshot_bytes(v4).ok());
}

TEST(SnapshotIds, Version2IdsBeyondTheSlotRangeAreRejectedClearly) {
  world::World a;
  ASSERT_TRUE(a.add_type(soldier_type()).ok());
  const auto v2 = as_version2(as_version3(a.save_snapshot_bytes()), (1u << 20) + 5);
  world::World b;
  ASSERT_TRUE(b.add_type(soldier_type()).ok());
  const auto r = b.load_snapshot_bytes(v2);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("version 2 snapshot whose character ids reach 1048580"), std::string::npos)
      << r.error().message;
  // Just inside the range it loads (every slot free).
  EXPECT_TRUE(b.load_snapshot_bytes(as_version2(as_version3(a.save_snapshot_bytes()), 1u << 20)).ok());
  EXPECT_EQ(*b.spawn("soldier"), world::SlotTable::make_id(1, 1));
}

// Entity ids only wrap after 2^32 - 1 add_entity calls; a snapshot gets a world there at once.
// The counter then skips 0 (kNoId) and the ids still in use.
TEST(SnapshotIds, EntityIdsSkipZeroAndLiveIdsWhenTheCounterWraps) {
  world::World a;
  ASSERT_TRUE(a.add_type(soldier_type()).ok());
  ASSERT_EQ(a.add_entity(world::EntityKind::kEnemy, Vec3(0.0f)), 1u);
  ASSERT_EQ(a.add_entity(world::EntityKind::kPlayer, Vec3(0.0f)), 2u);
  auto bytes = as_version3(a.save_snapshot_bytes());
  const size_t next_entity_at = kSlotTableAt + 8 + 8;  // no slots, no free list
  ASSERT_EQ(bytes[next_entity_at], 3);
  for (size_t i = 0; i < 4; ++i) bytes[next_entity_at + i] = 0xFF;  // next: 2^32 - 1
  world::World b;
  ASSERT_TRUE(b.add_type(soldier_type()).ok());
  ASSERT_TRUE(b.load_snapshot_bytes(bytes).ok());
  EXPECT_EQ(b.add_entity(world::EntityKind::kEnemy, Vec3(0.0f)), 0xFFFFFFFFu);
  EXPECT_EQ(b.add_entity(world::EntityKind::kEnemy, Vec3(0.0f)), 3u);  // not 0, 1 or 2
  ASSERT_TRUE(b.remove_entity(1));
  const auto after = b.save_snapshot_bytes();
  world::World c;
  ASSERT_TRUE(c.add_type(soldier_type()).ok());
  ASSERT_TRUE(c.load_snapshot_bytes(after).ok());  // ids above the counter are fine after a wrap
  EXPECT_EQ(c.add_entity(world::EntityKind::kEnemy, Vec3(0.0f)), 4u);
  // Repeated entity ids are not a state a World can reach.
  auto twice = bytes;
  const size_t first_entity = next_entity_at + 4 + 8;
  twice[first_entity] = 2;  // entity 1 becomes a second entity 2
  EXPECT_FALSE(b.load_snapshot_bytes(twice).ok());
}

TEST(SnapshotIds, UnknownVersionsNameEveryReadableOne) {
  world::World a;
  ASSERT_TRUE(a.add_type(soldier_type()).ok());
  auto bytes = a.save_snapshot_bytes();
  bytes[8] = 5;
  const auto r = a.load_snapshot_bytes(bytes);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("unsupported snapshot version 5 (this build reads 2, 3 and 4)"), std::string::npos)
      << r.error().message;
}

}  // namespace
}  // namespace guff::test
