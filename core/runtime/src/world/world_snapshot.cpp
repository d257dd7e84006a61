// World snapshots: save / load, canonical bytes (world/snapshot_codec.h; the format is in
// docs/processing.md "Snapshot format"). Version 4 holds the version 3 records in sections, each
// with a CRC-32C, and a CRC-32C over the whole file, all verified before any record is read.
// Version 3 stores the id slot table (generations and the free list in order), so a restored
// world hands out the same ids as the original would; version 2 files (ids never reused) still
// load when their ids map exactly onto generation-0 ids. Versions 2 and 3 carry no checksum.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "guff/base/atomic_file.h"
#include "guff/base/crc32c.h"
#include "guff/world/world.h"
#include "world/snapshot_codec.h"
#include "world/world_internal.h"

namespace guff::world {
namespace detail {

// The world's own records in the snapshot codec (world/snapshot_codec.h).
template <class C, class T>
requires std::is_same_v<std::remove_const_t<T>, CharacterState>
void fields(C& c, T& s) {
  static_assert(sizeof(CharacterState) == 224, "CharacterState changed: update its snapshot fields");
  c(s.id), c(s.heading), c(s.position), c(s.clock), c(s.anim), c(s.fsm), c(s.bounds);
}
template <class C, class T>
requires std::is_same_v<std::remove_const_t<T>, Command>
void fields(C& c, T& m) {
  static_assert(sizeof(Command) == 40, "Command changed: update its snapshot fields");
  c(m.kind), c(m.id), c(m.value), c(m.f), c(m.v), c(m.dir);
}

}  // namespace detail

namespace {

using detail::CharacterState;
using detail::Command;
using detail::Pool;

constexpr char kMagic[8] = {'G', 'U', 'F', 'F', 'S', 'N', 'P', '1'};
// 4: the v3 records in checksummed sections (CRC-32C per section and over the whole file).
// 3: the id slot table (generations, free list) instead of the next character id.
// 2: the canonical field-by-field codec (1 wrote records raw, padding included).
constexpr uint32_t kVersion = 4;
constexpr uint32_t kVersion3 = 3;
constexpr uint32_t kVersion2 = 2;

// v4 framing: after magic and version, u32 section count; each section is u32 kind, u32 CRC-32C
// of its payload, u64 payload length, payload; then u32 CRC-32C of every byte before it.
constexpr uint32_t kWorldSection = 1;  // tick, time, slot table, entities, commands, shots, pool count
constexpr uint32_t kPoolSection = 2;   // one character type's characters and poses
constexpr size_t kSectionHeader = 16;
constexpr size_t kSectionsAt = 16;  // magic 8 + version 4 + count 4

const char* section_name(uint32_t kind) {
  return kind == kWorldSection ? "world" : kind == kPoolSection ? "character pool" : "unknown";
}

uint32_t get_u32(std::span<const uint8_t> b, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v |= uint32_t(b[at + i]) << (8 * i);
  return v;
}
uint64_t get_u64(std::span<const uint8_t> b, size_t at) {
  uint64_t v = 0;
  for (size_t i = 0; i < 8; ++i) v |= uint64_t(b[at + i]) << (8 * i);
  return v;
}
void put(std::vector<uint8_t>& b, size_t at, uint64_t v, size_t n) {
  for (size_t i = 0; i < n; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}
std::string hex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08X", v);
  return buf;
}

struct Section {
  uint32_t kind = 0;
  size_t begin = 0, end = 0;  // the payload
};

// Checks the v4 framing and every checksum; fills `out` with the sections. The problem and its
// byte offset, or an empty message. Per section first (a damaged payload is named with its
// section), then the whole file (which also covers the framing).
std::pair<std::string, size_t> verify_sections(std::span<const uint8_t> b, std::vector<Section>& out) {
  if (b.size() < kSectionsAt + 4) return {"truncated snapshot (no section table)", b.size()};
  const size_t trailer = b.size() - 4;
  const uint32_t count = get_u32(b, 12);
  if (count == 0 || count > (trailer - kSectionsAt) / kSectionHeader)
    return {"invalid section count " + std::to_string(count), 12};
  size_t at = kSectionsAt;
  for (uint32_t k = 0; k < count; ++k) {
    if (trailer - at < kSectionHeader)
      return {"truncated snapshot: section " + std::to_string(k) + " of " + std::to_string(count) + " is missing", at};
    Section s;
    s.kind = get_u32(b, at);
    const uint32_t stored = get_u32(b, at + 4);
    const uint64_t length = get_u64(b, at + 8);
    if (length > trailer - at - kSectionHeader)
      return {"truncated snapshot: section " + std::to_string(k) + " (" + section_name(s.kind) + ") says " +
                  std::to_string(length) + " bytes, " + std::to_string(trailer - at - kSectionHeader) + " follow",
              at + 8};
    s.begin = at + kSectionHeader;
    s.end = s.begin + size_t(length);
    const uint32_t computed = crc32c(b.subspan(s.begin, s.end - s.begin));
    if (computed != stored)
      return {"checksum mismatch in section " + std::to_string(k) + " (" + section_name(s.kind) + ", bytes " +
                  std::to_string(s.begin) + ".." + std::to_string(s.end) + "): stored " + hex(stored) + ", computed " +
                  hex(computed) + "; the file is damaged",
              s.begin};
    out.push_back(s);
    at = s.end;
  }
  if (at != trailer) return {std::to_string(trailer - at) + " bytes after the last section", at};
  const uint32_t stored = get_u32(b, trailer), computed = crc32c(b.first(trailer));
  if (stored != computed)
    return {"checksum mismatch over the whole snapshot: stored " + hex(stored) + ", computed " + hex(computed) +
                "; the file is damaged",
            trailer};
  return {};
}

bool finite(double v) { return std::isfinite(v); }
bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// A restored record may only hold what the World itself could have produced: indices in range,
// clocks finite and within their sequences. Returns what is wrong, or null.
const char* check_record(const CharacterState& c, const CharacterType& type) {
  const auto seqs = type.sequences();
  const auto& fsm = type.fsm();
  const auto player_ok = [&](const playback::Player& p) {
    return p.sequence >= 0 && size_t(p.sequence) < seqs.size() && finite(p.frame) && p.frame >= 0.0 &&
           p.frame <= double(seqs[size_t(p.sequence)].length()) + 1e-6 && p.cycles >= 0;
  };
  const playback::Blend& b = c.anim.blend;
  if (!player_ok(c.anim.current)) return "current sequence or frame out of range";
  if (b.active && !player_ok(c.anim.following)) return "following sequence or frame out of range";
  // A finished blend resets both flags; a frozen side without a blend has no pose to sample.
  if (b.frozen && !b.active) return "a frozen blend that is not active";
  if (!finite(b.elapsed) || b.elapsed < 0.0 || b.params.blend_frames < 0 || !finite(b.offset) || b.transition < -1 ||
      b.transition >= int32_t(fsm.transitions().size()))
    return "blend out of range";
  if (c.fsm.state < 0 || size_t(c.fsm.state) >= fsm.states().size() || c.fsm.forced_state < -1 ||
      c.fsm.forced_state >= int32_t(fsm.states().size()) || c.fsm.pending_hits < 0 || !finite(c.fsm.last_threat))
    return "FSM state out of range";
  if (!finite(c.position) || !std::isfinite(c.heading) || !finite(c.clock)) return "transform or clock not finite";
  return nullptr;
}

// What a snapshot holds, as spans: into the live world (save_snapshot_bytes) or into a copy
// (encode_snapshot).
struct View {
  uint64_t tick = 0;
  double time = 0.0;
  std::span<const uint16_t> generations;
  std::span<const uint32_t> free_slots;
  EntityId next_entity = 0;
  std::span<const Entity> entities;
  std::span<const Command> commands;
  std::span<const ShotResult> shots;
  struct PoolView {
    const std::string* name = nullptr;
    uint64_t joints = 0;
    std::span<const CharacterState> chars;
    std::span<const Transform> poses;
  };
  std::vector<PoolView> pools;
};

std::vector<uint8_t> encode(const View& v, std::vector<uint8_t> storage = {}) {
  snapshot::Writer w;
  w.out = std::move(storage);
  w.out.clear();
  size_t size =
      64 + 2 * v.generations.size() + 4 * v.free_slots.size() + snapshot::encoded_size<Entity>() * v.entities.size() +
      snapshot::encoded_size<Command>() * v.commands.size() + snapshot::encoded_size<ShotResult>() * v.shots.size();
  for (const View::PoolView& p : v.pools)
    size += 48 + p.name->size() + snapshot::encoded_size<CharacterState>() * p.chars.size() +
            snapshot::encoded_size<Transform>() * p.poses.size();
  w.out.reserve(size);
  w.raw(kMagic, sizeof kMagic);
  w(kVersion);
  w(uint32_t(1 + v.pools.size()));
  const auto begin_section = [&w](uint32_t kind) {
    const size_t at = w.out.size();
    w(kind)(uint32_t{0})(uint64_t{0});  // checksum and length: filled in by end_section
    return at;
  };
  const auto end_section = [&w](size_t at) {
    const size_t begin = at + kSectionHeader;
    put(w.out, at + 4, crc32c(std::span<const uint8_t>(w.out).subspan(begin)), 4);
    put(w.out, at + 8, w.out.size() - begin, 8);
  };
  size_t at = begin_section(kWorldSection);
  w(v.tick)(v.time);
  w.array(v.generations);
  w.array(v.free_slots);
  w(v.next_entity);
  w.array(v.entities);
  w.array(v.commands);
  w.array(v.shots);
  w(uint64_t(v.pools.size()));
  end_section(at);
  for (const View::PoolView& p : v.pools) {
    at = begin_section(kPoolSection);
    w.string(*p.name);
    w(p.joints);
    w.array(p.chars);
    w.array(p.poses);
    end_section(at);
  }
  w(crc32c(w.out));
  return std::move(w.out);
}

void slot_table_arrays(const SlotTable& t, std::vector<uint16_t>& generations, std::vector<uint32_t>& free_slots) {
  generations.resize(t.size() - 1);
  for (size_t s = 1; s < t.size(); ++s) generations[s - 1] = static_cast<uint16_t>(t.slot(uint32_t(s)).generation);
  free_slots.clear();
  free_slots.reserve(t.free_count());
  t.for_each_free([&free_slots](uint32_t s) { free_slots.push_back(s); });
}

}  // namespace

// The owned arrays of a snapshot (World::copy_snapshot).
struct World::SnapshotCopy {
  uint64_t tick = 0;
  double time = 0.0;
  std::vector<uint16_t> generations;
  std::vector<uint32_t> free_slots;
  EntityId next_entity = 0;
  std::vector<Entity> entities;
  std::vector<Command> commands;
  std::vector<ShotResult> shots;
  struct PoolCopy {
    std::shared_ptr<const CharacterType> type;
    uint64_t joints = 0;
    std::vector<CharacterState> chars;
    std::vector<Transform> poses;
  };
  std::vector<PoolCopy> pools;
};

std::vector<uint8_t> World::save_snapshot_bytes() const {
  std::vector<uint16_t> generations;
  std::vector<uint32_t> free_slots;
  slot_table_arrays(impl_->slots, generations, free_slots);
  View v{tick_, time_, generations, free_slots, impl_->next_entity, entities_, impl_->commands, shot_results_, {}};
  for (const Pool& p : impl_->pools) v.pools.push_back({&p.type->name(), uint64_t(p.joints), p.chars, p.poses});
  return encode(v);
}

void World::copy_snapshot(std::shared_ptr<SnapshotCopy>& copy) const {
  if (copy == nullptr) copy = std::make_shared<SnapshotCopy>();
  SnapshotCopy& c = *copy;
  c.tick = tick_;
  c.time = time_;
  slot_table_arrays(impl_->slots, c.generations, c.free_slots);
  c.next_entity = impl_->next_entity;
  // assign() keeps each vector's storage: no new pages once it has grown.
  c.entities.assign(entities_.begin(), entities_.end());
  c.commands.assign(impl_->commands.begin(), impl_->commands.end());
  c.shots.assign(shot_results_.begin(), shot_results_.end());
  c.pools.resize(impl_->pools.size());
  for (size_t i = 0; i < impl_->pools.size(); ++i) {
    const Pool& p = impl_->pools[i];
    c.pools[i].type = p.type;
    c.pools[i].joints = uint64_t(p.joints);
    c.pools[i].chars.assign(p.chars.begin(), p.chars.end());
    c.pools[i].poses.assign(p.poses.begin(), p.poses.end());
  }
}

void World::encode_snapshot(const SnapshotCopy& c, std::vector<uint8_t>& out) {
  View v{c.tick, c.time, c.generations, c.free_slots, c.next_entity, c.entities, c.commands, c.shots, {}};
  for (const SnapshotCopy::PoolCopy& p : c.pools) v.pools.push_back({&p.type->name(), p.joints, p.chars, p.poses});
  out = encode(v, std::move(out));
}

uint64_t World::snapshot_tick(const SnapshotCopy& c) { return c.tick; }
double World::snapshot_time(const SnapshotCopy& c) { return c.time; }

Result<bool> World::load_snapshot_bytes(std::span<const uint8_t> bytes) {
  snapshot::Reader r(bytes);
  const auto bad = [&r](const std::string& what) {
    return Error{"snapshot", 0, 0, what + " (at byte " + std::to_string(r.at()) + ")"};
  };
  char magic[8];
  uint32_t version = 0;
  if (!r.raw(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
    return bad("not a Guff snapshot (bad magic)");
  if (!r(version).ok || (version != kVersion && version != kVersion3 && version != kVersion2))
    return bad("unsupported snapshot version " + std::to_string(version) + " (this build reads " +
               std::to_string(kVersion2) + ", " + std::to_string(kVersion3) + " and " + std::to_string(kVersion) + ")");
  // v4: every checksum first, then the records section by section (each must fill its section).
  std::vector<Section> sections;
  size_t section = 0;
  if (version == kVersion) {
    const auto [problem, at] = verify_sections(bytes, sections);
    if (!problem.empty()) return Error{"snapshot", 0, 0, problem + " (at byte " + std::to_string(at) + ")"};
  }
  const auto enter = [&](uint32_t kind) {
    if (version != kVersion) return true;
    if (section >= sections.size() || sections[section].kind != kind) return false;
    r.skip(sections[section].begin - r.at());
    return r.ok;
  };
  const auto leave = [&] { return version != kVersion || r.at() == sections[section++].end; };
  if (!enter(kWorldSection)) return bad("the first section is not the world section");
  uint64_t tick = 0;
  double time = 0.0;
  // v3, v4: the slot table as saved. v2: built below from the next character id.
  std::vector<uint16_t> generations;
  std::vector<uint32_t> free_slots;
  CharacterId next_id = 0;  // v2 only
  EntityId next_entity = 0;
  std::vector<Entity> entities;
  std::vector<Command> commands;
  std::vector<ShotResult> shots;
  uint64_t npools = 0;
  r(tick)(time);
  if (version != kVersion2) {
    r.array(generations, kMaxCharacters);
    r.array(free_slots, kMaxCharacters);
  } else {
    r(next_id);
  }
  r(next_entity);
  r.array(entities);
  r.array(commands);
  r.array(shots);
  r(npools);
  if (!r.ok) return bad("truncated or damaged header");
  if (!leave()) return bad("the world section's records do not fill it");
  if (version == kVersion && npools + 1 != sections.size()) return bad("pool count does not match the sections");
  if (next_entity == 0 || !std::isfinite(time) || npools > types_.size()) return bad("invalid header");
  if (version == kVersion2) {
    if (next_id == 0 || next_id > (1u << 24)) return bad("invalid header");
    // v2 ids were never reused: id n maps exactly onto slot n, generation 0, while n < 2^20.
    if (next_id > kMaxCharacters + 1)
      return bad("version 2 snapshot whose character ids reach " + std::to_string(next_id - 1) +
                 ": only ids below 2^20 map onto this build's generational ids; load it with a build that "
                 "writes version 2 and recreate the characters, or start from a new snapshot");
  }
  for (const uint16_t g : generations)
    if (g >= kCharacterGenerations) return bad("invalid slot generation");
  // Live entity ids are unique and never 0 (v2 also had them below the next id).
  std::vector<EntityId> entity_ids;
  entity_ids.reserve(entities.size());
  for (const Entity& e : entities) {
    if (e.id == kNoId || (version == kVersion2 && e.id >= next_entity) || uint8_t(e.kind) > 1 || !finite(e.position))
      return bad("invalid entity record");
    entity_ids.push_back(e.id);
  }
  std::sort(entity_ids.begin(), entity_ids.end());
  if (std::adjacent_find(entity_ids.begin(), entity_ids.end()) != entity_ids.end()) return bad("repeated entity id");
  for (const Command& c : commands)
    if (uint8_t(c.kind) > uint8_t(Command::Kind::kTeleport)) return bad("invalid queued command");
  std::vector<Pool> pools(impl_->pools.size());
  for (size_t i = 0; i < pools.size(); ++i) {
    pools[i].type = impl_->pools[i].type;
    pools[i].joints = impl_->pools[i].joints;
  }
  // The table's slots are 1 .. nslots; every one is live (one character) or free, never both.
  const size_t nslots = version != kVersion2 ? generations.size() : size_t(next_id) - 1;
  std::vector<uint8_t> used(nslots + 1, 0);  // 1: live, 2: free
  std::vector<bool> seen_type(types_.size(), false);
  for (uint64_t k = 0; k < npools; ++k) {
    std::string name;
    uint64_t joints = 0;
    if (!enter(kPoolSection)) return bad("section " + std::to_string(section) + " is not a character pool");
    if (!r.string(name) || !r(joints).ok) return bad("truncated snapshot");
    size_t ti = 0;
    while (ti < types_.size() && types_[ti]->name() != name) ++ti;
    if (ti == types_.size()) return bad("character type \"" + name + "\" is not registered in this world");
    if (seen_type[ti]) return bad("character type \"" + name + "\" appears twice");
    seen_type[ti] = true;
    Pool& p = pools[ti];
    if (joints != p.joints) return bad("character type \"" + name + "\" has a different joint count");
    if (!r.array(p.chars, nslots) || !r.array(p.poses)) return bad("truncated snapshot");
    if (p.poses.size() != p.chars.size() * 3 * p.joints) return bad("pose data does not match the characters");
    for (size_t i = 0; i < p.chars.size(); ++i) {
      const CharacterState& c = p.chars[i];
      const uint32_t s = character_slot(c.id), g = character_generation(c.id);
      const uint32_t expected_g = version != kVersion2 && s >= 1 && s <= nslots ? generations[s - 1] : 0;
      if (s == 0 || s > nslots || g != expected_g || used[s] != 0) return bad("invalid or repeated character id");
      if (const char* why = check_record(c, *p.type)) return bad("character " + std::to_string(c.id) + ": " + why);
      used[s] = 1;
    }
    if (!leave()) return bad("character pool \"" + name + "\" does not fill its section");
  }
  if (version == kVersion) r.skip(4);  // the whole file's checksum, verified above
  if (r.left() != 0) return bad("trailing bytes after the snapshot");
  if (version == kVersion2) {
    // The v2 world despawned the ids it no longer holds: their slots are free, oldest (lowest)
    // first, and their next generation is 1 (generation 0 was the v2 id).
    generations.assign(nslots, 0);
    for (uint32_t s = 1; s <= nslots; ++s)
      if (used[s] == 0) {
        generations[s - 1] = 1;
        free_slots.push_back(s);
      }
  }
  for (const uint32_t s : free_slots) {
    if (s == 0 || s > nslots || used[s] != 0) return bad("invalid or repeated free slot");
    used[s] = 2;
  }
  if (std::count(used.begin() + 1, used.end(), uint8_t{0}) != 0) return bad("slot neither live nor free");

  SlotTable table;
  table.reset(generations);
  for (size_t ti = 0; ti < pools.size(); ++ti)
    for (size_t i = 0; i < pools[ti].chars.size(); ++i)
      table.set_live(character_slot(pools[ti].chars[i].id), static_cast<int32_t>(ti), static_cast<int32_t>(i));
  for (const uint32_t s : free_slots) table.push_free(s);
  tick_ = tick;
  time_ = time;
  entities_ = std::move(entities);
  shot_results_ = std::move(shots);
  impl_->commands = std::move(commands);
  impl_->commands.reserve(options_.command_capacity);
  impl_->next_entity = next_entity;
  impl_->pools = std::move(pools);
  impl_->slots = std::move(table);
  return true;
}

Result<bool> World::save_snapshot(const std::string& path) const {
  return write_file_atomic(path, save_snapshot_bytes());
}

Result<bool> World::load_snapshot(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path, 0, 0, "cannot open file"};
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  auto r = load_snapshot_bytes(bytes);
  if (!r) {
    Error e = r.error();
    e.file = path;
    return e;
  }
  return true;
}

}  // namespace guff::world
