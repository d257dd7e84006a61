// Snapshot version 4: checksummed sections (docs/processing.md "Snapshot format"). Issue 13 (1):
// 32 % of corrupted v3 copies loaded without complaint; every damaged v4 file is rejected with a
// message naming the file, the section and the byte. And the off-thread path: a copy encodes to
// the bytes of the moment it was taken.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "guff/world/world.h"
#include "support/test_support.h"
#include "world/snapshot_bytes.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

constexpr double kTick = 1.0 / 60.0;

// A small world with characters, an entity, a queued command and shot results.
struct Small {
  world::World w;
  std::vector<world::CharacterId> ids;
  explicit Small(int n = 3) {
    EXPECT_TRUE(w.add_type(soldier_type()).ok());
    for (int i = 0; i < n; ++i) {
      world::SpawnParams p;
      p.position = Vec3(float(i) * 200.0f, 0.0f, 0.0f);
      p.state = i % 2 == 0 ? "patrol" : "idle";
      ids.push_back(*w.spawn("soldier", p));
    }
    const auto e = w.add_entity(world::EntityKind::kEnemy, Vec3(-400.0f, 0.0f, 40.0f));
    for (int t = 0; t < 30; ++t) {
      if (t == 10) w.fire(world::Shot{e, Vec3(-400.0f, 0.0f, 40.0f), Vec3(1, 0, 0)});
      w.tick(kTick);
    }
    w.damage(ids[0]);  // queued
  }
};

std::string load_error(world::World& w, const std::vector<uint8_t>& bytes) {
  const auto r = w.load_snapshot_bytes(bytes);
  return r.ok() ? std::string() : r.error().message;
}

TEST(SnapshotChecksum, EveryBitFlipAnywhereIsRejected) {
  Small a(2);
  const auto bytes = a.w.save_snapshot_bytes();
  ASSERT_EQ(bytes[8], 4);
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  // One bit in each byte (which bit varies), over the whole file.
  size_t rejected = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    auto damaged = bytes;
    damaged[i] ^= static_cast<uint8_t>(1u << (i % 8));
    rejected += !w.load_snapshot_bytes(damaged).ok();
  }
  EXPECT_EQ(rejected, bytes.size());
  // Overwriting a run of bytes (a torn sector) is caught too.
  for (size_t at = 0; at + 512 <= bytes.size(); at += 4096) {
    auto torn = bytes;
    std::fill(torn.begin() + static_cast<std::ptrdiff_t>(at), torn.begin() + static_cast<std::ptrdiff_t>(at + 512),
              uint8_t{0});
    if (torn != bytes) {
      EXPECT_FALSE(w.load_snapshot_bytes(torn).ok()) << at;
    }
  }
  EXPECT_TRUE(w.load_snapshot_bytes(bytes).ok());
}

TEST(SnapshotChecksum, MessagesNameTheFileTheSectionAndTheByte) {
  Small a;
  const auto bytes = a.w.save_snapshot_bytes();
  const auto sections = snapshot_sections(bytes);
  ASSERT_EQ(sections.size(), 2u);  // the world, one pool (the soldier)
  ASSERT_EQ(sections.back().end + 4, bytes.size());
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());

  auto in_pool = bytes;
  const size_t at = sections[1].begin + 100;
  in_pool[at] ^= 0x10;
  const std::string dir = temp_dir("snapshot-checksum");
  const std::string path = dir + "/damaged.snap";
  {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(in_pool.data()), static_cast<std::streamsize>(in_pool.size()));
  }
  const auto r = w.load_snapshot(path);
  ASSERT_FALSE(r.ok());
  const std::string expected_start = path + ": checksum mismatch in section 1 (character pool, bytes " +
                                     std::to_string(sections[1].begin) + ".." + std::to_string(sections[1].end) +
                                     "): stored 0x";
  EXPECT_EQ(r.error().to_string().rfind(expected_start, 0), 0u) << r.error().to_string();
  EXPECT_NE(r.error().message.find("the file is damaged (at byte " + std::to_string(sections[1].begin) + ")"),
            std::string::npos)
      << r.error().message;

  // The world section, likewise.
  auto in_world = bytes;
  in_world[sections[0].begin + 3] ^= 0x01;
  EXPECT_EQ(load_error(w, in_world).rfind("checksum mismatch in section 0 (world, bytes ", 0), 0u);
  // The framing is covered by the whole file's checksum: a section kind changed.
  auto kind = bytes;
  kind[sections[1].header] = 7;
  EXPECT_EQ(load_error(w, kind).rfind("checksum mismatch over the whole snapshot: stored 0x", 0), 0u)
      << load_error(w, kind);
  // A cut file says what is missing, and where.
  const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(sections[1].begin + 50));
  EXPECT_EQ(load_error(w, cut).rfind("truncated snapshot: section 1 (character pool) says ", 0), 0u)
      << load_error(w, cut);
  EXPECT_EQ(load_error(w, bytes), "");
}

// The record checks still run behind the checksums: an impossible record with valid checksums.
TEST(SnapshotChecksum, ResealedImpossibleRecordsAreStillRejected) {
  Small a;
  auto bytes = a.w.save_snapshot_bytes();
  const auto sections = snapshot_sections(bytes);
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  // The world section's next entity id (after tick 8, time 8, two empty-ish arrays) set to 0.
  auto resealed = bytes;
  const size_t slots_at = sections[0].begin + 16;
  const size_t nslots = size_t(snapshot_u64(resealed, slots_at));
  const size_t free_at = slots_at + 8 + 2 * nslots;
  const size_t next_entity_at = free_at + 8 + 4 * size_t(snapshot_u64(resealed, free_at));
  snapshot_put_u32(resealed, next_entity_at, 0);
  EXPECT_NE(load_error(w, resealed), "");  // the checksum first
  reseal(resealed);
  EXPECT_EQ(load_error(w, resealed), "invalid header (at byte " + std::to_string(sections[0].end) + ")");
  // A section longer than its records: one byte more in the pool's section, resealed.
  auto padded = bytes;
  padded.insert(padded.begin() + static_cast<std::ptrdiff_t>(sections[1].end), uint8_t{0});
  snapshot_put_u32(padded, sections[1].header + 8, static_cast<uint32_t>(sections[1].end - sections[1].begin + 1));
  reseal(padded);
  EXPECT_EQ(load_error(w, padded),
            "character pool \"soldier\" does not fill its section (at byte " + std::to_string(sections[1].end) + ")");
  EXPECT_EQ(load_error(w, bytes), "");
}

// A character whose blend is "frozen" but not active: no World makes one (a finished blend resets
// both), and its pose cannot be sampled, so ticking it stopped the server on an assertion (found
// by fuzz_snapshot in CI). It is refused on load with the character named, the world untouched.
TEST(SnapshotChecksum, AFrozenBlendThatIsNotActiveIsRejected) {
  Small a(1);
  a.w.tick(kTick);  // the queued damage applied; the one soldier is not blending
  const auto bytes = a.w.save_snapshot_bytes();
  const auto sections = snapshot_sections(bytes);
  // The pool section: name (u64 length + bytes), joints u64, count u64, then the records; in a
  // record id 4, heading 4, position 12, clock 8, current and following players 17 each, then the
  // blend's active and frozen bytes.
  const size_t name_at = sections[1].begin;
  const size_t record_at = name_at + 8 + size_t(snapshot_u64(bytes, name_at)) + 8 + 8;
  const size_t active_at = record_at + 28 + 2 * 17, frozen_at = active_at + 1;
  ASSERT_EQ(bytes[active_at], 0);
  ASSERT_EQ(bytes[frozen_at], 0);
  auto bad = bytes;
  bad[frozen_at] = 1;
  reseal(bad);
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  ASSERT_EQ(load_error(w, bytes), "");
  const uint64_t tick = w.tick_count();
  const std::string error = load_error(w, bad);
  EXPECT_NE(error.find("character " + std::to_string(a.ids[0]) + ": a frozen blend that is not active"),
            std::string::npos)
      << error;
  EXPECT_EQ(w.tick_count(), tick);  // the loaded world is kept
  EXPECT_EQ(w.save_snapshot_bytes(), bytes);
  w.tick(kTick);
}

// Versions 2 and 3 still load; saved again they are version 4 with the same records.
TEST(SnapshotChecksum, Version3LoadsAndResavesAsVersion4) {
  Small a;
  const auto v4 = a.w.save_snapshot_bytes();
  world::World w;
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  ASSERT_TRUE(w.load_snapshot_bytes(as_version3(v4)).ok());
  EXPECT_EQ(w.save_snapshot_bytes(), v4);
}

// copy_snapshot is what the owner pays; encode_snapshot, on any thread, gives the bytes of the
// moment of the copy however far the world has ticked since.
TEST(SnapshotChecksum, ACopyEncodesToTheBytesOfItsMoment) {
  Small a(4);
  const auto then = a.w.save_snapshot_bytes();
  std::shared_ptr<world::World::SnapshotCopy> copy;
  a.w.copy_snapshot(copy);
  for (int t = 0; t < 20; ++t) a.w.tick(kTick);
  a.w.despawn(a.ids[1]);
  ASSERT_TRUE(a.w.spawn("soldier").ok());
  std::vector<uint8_t> encoded;
  std::thread([&] { world::World::encode_snapshot(*copy, encoded); }).join();
  EXPECT_EQ(encoded, then);
  const auto now = a.w.save_snapshot_bytes();
  EXPECT_NE(now, then);
  // Reused, the copy and the buffer give the bytes of the new moment (fewer characters of one
  // pool, the same storage).
  const uint8_t* storage = encoded.data();
  a.w.copy_snapshot(copy);
  world::World::encode_snapshot(*copy, encoded);
  EXPECT_EQ(encoded, now);
  EXPECT_EQ(encoded.data(), storage);
}

}  // namespace
}  // namespace guff::test
