// World snapshots: save / load, canonical bytes (world/snapshot_codec.h; the format is in
// docs/processing.md "Snapshot format"). Version 3 stores the id slot table (generations and the
// free list in order), so a restored world hands out the same ids as the original would; version
// 2 files (ids never reused) still load when their ids map exactly onto generation-0 ids.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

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
// 3: the id slot table (generations, free list) instead of the next character id.
// 2: the canonical field-by-field codec (1 wrote records raw, padding included).
constexpr uint32_t kVersion = 3;
constexpr uint32_t kVersion2 = 2;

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
  if (!finite(b.elapsed) || b.elapsed < 0.0 || b.params.blend_frames < 0 || !finite(b.offset) || b.transition < -1 ||
      b.transition >= int32_t(fsm.transitions().size()))
    return "blend out of range";
  if (c.fsm.state < 0 || size_t(c.fsm.state) >= fsm.states().size() || c.fsm.forced_state < -1 ||
      c.fsm.forced_state >= int32_t(fsm.states().size()) || c.fsm.pending_hits < 0 || !finite(c.fsm.last_threat))
    return "FSM state out of range";
  if (!finite(c.position) || !std::isfinite(c.heading) || !finite(c.clock)) return "transform or clock not finite";
  return nullptr;
}

}  // namespace

std::vector<uint8_t> World::save_snapshot_bytes() const {
  const SlotTable& t = impl_->slots;
  std::vector<uint16_t> generations(t.size() - 1);
  for (size_t s = 1; s < t.size(); ++s) generations[s - 1] = static_cast<uint16_t>(t.slot(uint32_t(s)).generation);
  std::vector<uint32_t> free_slots;
  free_slots.reserve(t.free_count());
  t.for_each_free([&free_slots](uint32_t s) { free_slots.push_back(s); });

  snapshot::Writer w;
  w.raw(kMagic, sizeof kMagic);
  w(kVersion);
  w(tick_)(time_);
  w.array(std::span<const uint16_t>(generations));
  w.array(std::span<const uint32_t>(free_slots));
  w(impl_->next_entity);
  w.array(std::span<const Entity>(entities_));
  w.array(std::span<const Command>(impl_->commands));
  w.array(std::span<const ShotResult>(shot_results_));
  w(uint64_t(impl_->pools.size()));
  for (const Pool& p : impl_->pools) {
    w.string(p.type->name());
    w(uint64_t(p.joints));
    w.array(std::span<const CharacterState>(p.chars));
    w.array(std::span<const Transform>(p.poses));
  }
  return std::move(w.out);
}

Result<bool> World::load_snapshot_bytes(std::span<const uint8_t> bytes) {
  snapshot::Reader r(bytes);
  const auto bad = [&r](const std::string& what) {
    return Error{"snapshot", 0, 0, what + " (at byte " + std::to_string(r.at()) + ")"};
  };
  char magic[8];
  uint32_t version = 0;
  if (!r.raw(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
    return bad("not a Guff snapshot (bad magic)");
  if (!r(version).ok || (version != kVersion && version != kVersion2))
    return bad("unsupported snapshot version " + std::to_string(version) + " (this build reads " +
               std::to_string(kVersion2) + " and " + std::to_string(kVersion) + ")");
  uint64_t tick = 0;
  double time = 0.0;
  // v3: the slot table as saved. v2: built below from the next character id.
  std::vector<uint16_t> generations;
  std::vector<uint32_t> free_slots;
  CharacterId next_id = 0;  // v2 only
  EntityId next_entity = 0;
  std::vector<Entity> entities;
  std::vector<Command> commands;
  std::vector<ShotResult> shots;
  uint64_t npools = 0;
  r(tick)(time);
  if (version == kVersion) {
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
  const size_t nslots = version == kVersion ? generations.size() : size_t(next_id) - 1;
  std::vector<uint8_t> used(nslots + 1, 0);  // 1: live, 2: free
  std::vector<bool> seen_type(types_.size(), false);
  for (uint64_t k = 0; k < npools; ++k) {
    std::string name;
    uint64_t joints = 0;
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
      const uint32_t expected_g = version == kVersion && s >= 1 && s <= nslots ? generations[s - 1] : 0;
      if (s == 0 || s > nslots || g != expected_g || used[s] != 0) return bad("invalid or repeated character id");
      if (const char* why = check_record(c, *p.type)) return bad("character " + std::to_string(c.id) + ": " + why);
      used[s] = 1;
    }
  }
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
  const std::vector<uint8_t> bytes = save_snapshot_bytes();
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (f) f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (f) f.close();
  if (!f) return Error{path, 0, 0, "cannot write file"};
  return true;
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
