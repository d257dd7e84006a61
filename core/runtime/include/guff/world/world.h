#pragma once
// World: every character of a game (or of a server) and the entities that interact with them,
// advanced together by tick(dt).
//
// Contract (who owns what, which thread may do what):
// * The World owns its characters' state and poses. CharacterTypes are shared and immutable
//   (std::shared_ptr<const CharacterType>): many worlds may share one type.
// * One thread owns the World (the "owner": e.g. the server's io_context thread). Every member
//   function is called from the owner only. tick() runs the update data-parallel over the
//   ThreadPool it was given (or on the caller alone) and returns when every character is done; nothing runs in between
//   ticks, so reads made by the owner between two ticks are race-free without locks.
// * Other threads read a copy: copy_frame() fills a caller-owned WorldFrame (reusing its
//   capacity, so it allocates only while the frame grows); wrap it in a shared_ptr<const ...> to
//   publish an immutable per-tick snapshot.
// * Commands (move an entity, fire a ray, damage, events, forced states, teleports) are queued
//   by the owner and applied in queue order at the start of the next tick, before any character
//   updates. Enqueueing may allocate (the queue grows); tick() never does after warm-up.
// * Deterministic: the same types, spawns, commands and dt give bit-identical state and poses
//   whatever the thread count (each character's update reads only its own state and the tick's
//   immutable inputs; everything that joins characters, such as which character a ray hits
//   first, is done serially in a fixed order).
// * Views (CharacterView, spans) stay valid until the next non-const call.
//
// Time: each character has ONE authoritative animation clock, in playback frames at its type's
// reference rate fps_ref, advanced by dt * fps_ref per tick (docs/processing.md). An observer at
// another rate samples that clock on its own grid (sample_observed, playback/timing.h).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/base/thread_pool.h"
#include "guff/jobs/jobs.h"
#include "guff/playback/transition.h"
#include "guff/world/character_type.h"
#include "guff/world/tick_cost.h"

namespace guff::world {

struct AnimState;  // guff/world/anim_state.h

// Character ids: generational slots (they survive snapshots). 0 is "none".
//
//   bit 31 ........ 20 19 ............ 0
//       generation       slot index
//
// A World keeps one slot per character it holds; despawn frees the slot and bumps its generation,
// and a later spawn reuses it (the oldest free slot first: FIFO), so an id is a 32-bit number
// (uint32 on the wire) and the World's memory is bounded by its peak live count, however many
// characters it spawns over its life. Slot 0 is never used, so no id is 0 (kNoId). A stale id
// (its character despawned, whether or not the slot is in use again) is unknown everywhere:
// contains() and despawn() return false, view() returns type == nullptr, commands queue nothing.
// A queued command whose character is gone by the next tick does nothing.
//
// Generations wrap after kCharacterGenerations uses of one slot: an id kept that long after its
// character left names the slot's occupant of 4096 generations later. FIFO reuse spreads
// despawns over every free slot, so with F free slots this takes at least 4096 * F despawns
// after the id's own; a client holding ids that long must re-check them (e.g. on the state
// stream). Ids are handed out in slot order while no slot is free: a world that never despawns
// hands out 1, 2, 3, ... (generation 0).
using CharacterId = uint32_t;
using EntityId = uint32_t;
inline constexpr uint32_t kNoId = 0;
inline constexpr uint32_t kCharacterSlotBits = 20;
inline constexpr uint32_t kCharacterGenerations = 1u << (32 - kCharacterSlotBits);  // 4096
// Characters a World holds at once (slots 1 .. 2^20 - 1): spawn fails beyond, with an Error.
inline constexpr uint32_t kMaxCharacters = (1u << kCharacterSlotBits) - 1;  // 1,048,575
inline constexpr uint32_t character_slot(CharacterId id) { return id & ((1u << kCharacterSlotBits) - 1); }
inline constexpr uint32_t character_generation(CharacterId id) { return id >> kCharacterSlotBits; }
// Entity ids count up from 1 and are not reused until the 32-bit counter wraps (after 2^32 - 1
// add_entity calls); it then skips 0 and every id still in use. Entities are few and live in one
// vector, so their memory is bounded by the live count already.

struct WorldOptions {
  // What a transition requested while a blend runs does (playback/transition.h): interrupt
  // (blend from the current blended pose, the default) or wait (the paper's behaviour).
  playback::BlendPolicy policy = playback::BlendPolicy::kInterrupt;
  // Command queue capacity reserved up front (it grows beyond when needed, outside tick()).
  size_t command_capacity = 1024;
};

// Where and how a character starts.
struct SpawnParams {
  Vec3 position{0.0f};   // world position of the model origin (Z up)
  float heading = 0.0f;  // radians about +Z; 0 faces +X (the model's forward)
  // Initial FSM state by name; empty: the configuration's fsm.initial_state (else its first state).
  std::string_view state;
};

// A world entity the characters react to: an enemy or a player. Entities have no animation; they
// are points that move and shoot (commands).
enum class EntityKind : uint8_t { kEnemy = 0, kPlayer = 1 };

struct Entity {
  EntityId id = kNoId;
  EntityKind kind = EntityKind::kEnemy;
  Vec3 position{0.0f};
};

// A ray fired by an entity (or by nobody: shooter kNoId). It hits the first character whose
// oriented bounding box it crosses within `range`; that character is shot (one hit).
struct Shot {
  EntityId shooter = kNoId;
  Vec3 origin{0.0f};
  Vec3 direction{1.0f, 0.0f, 0.0f};  // need not be unit length; zero never hits
  float range = 1e30f;
};

// What each Shot of the last tick did, in command order.
struct ShotResult {
  EntityId shooter = kNoId;
  CharacterId hit = kNoId;  // kNoId: missed
  float distance = 0.0f;    // along the normalised direction, when hit
};

// One character after the last tick. Strings and spans point into the World / its type.
struct CharacterView {
  CharacterId id = kNoId;
  const CharacterType* type = nullptr;
  std::string_view state;            // FSM state name
  std::string_view sequence;         // current sequence name
  std::string_view following;        // following sequence while a blend runs, else empty
  double frame = 0.0;                // playback frame of the current sequence, [0, L]
  float keyframe = 0.0f;             // the keyframe position that frame maps to (SampleJob's position)
  double following_frame = 0.0;      // playback frame of the following sequence (blending only)
  float blend_weight = 0.0f;         // t of eq. 3 (0: current only); 0 when not blending
  bool vertex_blend = false;         // the running blend cross-fades skinned vertices (skin() does it)
  bool ended = false;                // the current sequence played once and holds its last frame
  int life = 0;                      // hit points left (type's fsm.life at spawn; 0 with life 0 = immortal)
  double clock = 0.0;                // authoritative clock: playback frames at fps_ref since spawn
  uint64_t state_tick = 0;           // tick at which the FSM entered `state`
  Transform world;                   // model space -> world space (translation + heading about Z)
  Aabb bounds;                       // model-space bounds of the pose (animated bounds, conservative)
  std::span<const Transform> local;  // parent-relative pose, one per joint (root motion removed)
  std::span<const Transform> model;  // model-space pose (not including `world`)
};

// What an observer at `fps` sees of a character (sample_observed).
struct ObservedInfo {
  double clock = 0.0;          // the observer's quantised clock (<= the character's clock)
  int64_t observer_frame = 0;  // index of that frame on the observer's grid
  double factor = 1.0;         // adaptive factor a = min(1, fps / fps_ref)
};

// Caller-owned buffers for World::sample_observed (sized on first use; reused, so later calls
// allocate nothing). One per thread that samples.
struct ObserveScratch {
  std::vector<Transform> pose;
};

// Caller-owned buffers for World::skin (sized on first use; reused, so later calls allocate
// nothing).
struct SkinScratch {
  std::vector<Transform> local_a, local_b, model_a, model_b;
  std::vector<JointMatrix> palette;
  std::vector<Vec3> vertices;
};

// A copy of the world after one tick, for readers on other threads. Flat arrays: character i's
// poses are local[offset[i] .. offset[i] + joints[i]) and likewise model.
struct WorldFrame {
  uint64_t tick = 0;
  double time = 0.0;  // seconds of world time after the tick
  struct Character {
    CharacterId id = kNoId;
    const CharacterType* type = nullptr;  // keeps pointing at the World's shared type
    uint16_t state = 0;                   // index into type->fsm().state_name()
    uint16_t sequence = 0;                // index into type->sequences()
    int16_t following = -1;               // -1 when not blending
    int32_t life = 0;
    double frame = 0.0;
    float blend_weight = 0.0f;
    Transform world;
    uint32_t offset = 0;
    uint32_t joints = 0;
  };
  std::vector<Character> characters;
  std::vector<Transform> local;
  std::vector<Transform> model;
};

// Per-tick figures.
struct TickStats {
  uint64_t tick = 0;
  int characters = 0;
  int transitions = 0;  // blends started this tick
  int hits = 0;         // shots that hit a character
};

class World {
 public:
  // tick() runs data-parallel on `pool` (the caller's thread is its thread 0) or, when null, on
  // the caller alone. The pool is the caller's: it must outlive the World, and the caller may use
  // it between ticks (guffd encodes on it). Same results whatever the pool's size.
  explicit World(WorldOptions options = {}, ThreadPool* pool = nullptr);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // ---- types -------------------------------------------------------------------------------
  // Registers a type under its name (type->name()); fails if the name is taken by another type.
  Result<bool> add_type(std::shared_ptr<const CharacterType> type);
  // The registered type called `name`, or null.
  const CharacterType* find_type(std::string_view name) const;
  std::span<const std::shared_ptr<const CharacterType>> types() const { return types_; }

  // ---- characters --------------------------------------------------------------------------
  // Spawns a character of a registered type. Fails (Error message) on an unknown type or state,
  // or when kMaxCharacters are live. Allocates while the world grows past its peak (pose buffers,
  // slot table); call it outside the hot loop.
  Result<CharacterId> spawn(std::string_view type, const SpawnParams& params = {});
  // Removes a character; false when the id is unknown or stale. Other characters keep their ids;
  // this one's id is stale from now on (its slot is reused later under a new generation).
  bool despawn(CharacterId id);
  bool contains(CharacterId id) const;
  size_t num_characters() const;
  // Live characters of types()[type] (0 for an index out of range).
  size_t num_characters(size_t type) const;
  // Every live character's id, in update order (stable between spawns/despawns).
  void character_ids(std::vector<CharacterId>& out) const;
  // The character after the last tick; type == nullptr when the id is unknown.
  CharacterView view(CharacterId id) const;

  // ---- entities ----------------------------------------------------------------------------
  EntityId add_entity(EntityKind kind, Vec3 position);
  bool remove_entity(EntityId id);
  std::span<const Entity> entities() const { return entities_; }

  // ---- commands (queued; applied in order at the start of the next tick) -------------------
  // Each returns false, queueing nothing, when an id or name is unknown.
  bool move_entity(EntityId id, Vec3 position);
  // False for a shooter that is neither kNoId nor one of entities() (checked when queued).
  bool fire(const Shot& shot);
  // `hits` shots' worth of damage (fsm.damage_per_shot each) and the "shot" event, without a ray.
  bool damage(CharacterId id, int hits = 1);
  // Raises an FSM event by name ("detect", "shot", "death", "done", or any configured event).
  bool send_event(CharacterId id, std::string_view event);
  // Enters a state now (blending into its first sequence over the type's default blend).
  bool force_state(CharacterId id, std::string_view state);
  // Teleports a character (position of the model origin, heading about +Z).
  bool set_transform(CharacterId id, Vec3 position, float heading);

  // ---- time ----------------------------------------------------------------------------------
  // Applies the queued commands, then advances every character by dt seconds (dt >= 0):
  // shots, FSM, playback clocks, transitions, sampling, blending, local -> model. No allocation
  // after warm-up (the first tick and after spawns).
  TickStats tick(double dt);
  uint64_t tick_count() const { return tick_; }
  double time() const { return time_; }
  // What the last tick cost, per type (index = types()), measured by tick() itself, and the
  // running estimate of what one character of each type costs a tick (guff/world/tick_cost.h):
  // what admission control reads. Measuring takes two clock reads per 32 characters.
  std::span<const TypeTickCost> last_tick_costs() const;
  const TickCostEstimator& cost_estimate() const;
  // The results of the last tick's shots, in the order they were fired.
  std::span<const ShotResult> shot_results() const { return shot_results_; }

  // ---- observers (ARCHITECTURE.md "Time, frames and adaptive timing") ------------------------
  // Samples the character's pose as an observer at `fps` sees it now: the character's clock
  // quantised down to the observer's frame grid (a = min(1, fps / fps_ref); observer frame m is
  // at reference frame m / a), so a 30 fps observer sees every second reference frame. When the
  // quantised clock is the current one (the usual case: observers sample on ticks that fall on
  // their grid) this is exactly the tick's pose; otherwise the players are evaluated up to one
  // observer frame back within their current sequences. local_out (and model_out when not
  // empty) must hold the type's joint count. O(joints); allocation-free once `scratch`
  // has grown; const, and safe from several threads at once between ticks when each passes its
  // own scratch. False when the id is unknown or a span is too small.
  bool sample_observed(CharacterId id, double fps, ObserveScratch& scratch, std::span<Transform> local_out,
                       std::span<Transform> model_out = {}, ObservedInfo* info = nullptr) const;

  // The character's skinned vertex positions (model space) as an observer at `fps` sees them
  // (fps <= 0: the tick's own pose). While a blend whose cross-fade is on vertices runs
  // (Transition.cross_fade = CROSS_FADE_VERTICES), both sides are skinned and the positions
  // lerped — the paper's per-vertex cross-fade; otherwise this is the skin of the (joint-blended)
  // model pose. `out` must hold the mesh's vertex count. False when the id is unknown, the type
  // has no mesh or `out` is too small. Allocates only while `scratch` grows.
  bool skin(CharacterId id, double fps, std::span<Vec3> out, SkinScratch& scratch) const;

  // The character's replicated animation state (guff/world/anim_state.h) as an observer at `fps`
  // sees it (its `back` as sample_observed takes it; fps <= 0: the tick's own pose, back 0):
  // sample_local_pose of it is exactly sample_observed's local pose. A frozen side is the chain of
  // states the World recorded, or a view of the frozen pose (valid until the next non-const call)
  // when it has none. False when the id is unknown. Allocation-free.
  bool anim_state(CharacterId id, double fps, AnimState& out) const;

  // ---- readers on other threads ----------------------------------------------------------------
  // Copies the state after the last tick into `out` (reuses its capacity).
  void copy_frame(WorldFrame& out) const;

  // ---- snapshots -------------------------------------------------------------------------------
  // Writes the whole world state (ticks, time, the id slot table, entities, every character's
  // clocks, blend, FSM, life, transform and poses; queued commands too) to a binary file; restoring it into a
  // World with the same types registered gives bit-identical poses on every later tick.
  // Restored, the world also hands out the same ids as the original would. The format is in
  // docs/processing.md ("Snapshot format", version 4: sections with CRC-32C checksums, each and
  // the whole file verified on load; versions 2 and 3 still load). save_snapshot replaces the
  // file atomically (guff/base/atomic_file.h): a crash leaves the previous file or the new one.
  // Load errors name the file and the byte offset.
  Result<bool> save_snapshot(const std::string& path) const;
  Result<bool> load_snapshot(const std::string& path);
  // The same in memory.
  std::vector<uint8_t> save_snapshot_bytes() const;
  Result<bool> load_snapshot_bytes(std::span<const uint8_t> bytes);

  // Snapshots without stalling the owner: copy_snapshot() copies what a snapshot holds (arrays
  // copied whole, nothing encoded; the owner's only cost) and encode_snapshot() turns the copy
  // into the bytes save_snapshot_bytes() would have given then, on any thread, while the world
  // ticks on. The copy shares the (immutable) types and nothing else with the world.
  // copy_snapshot fills `copy` (null: a new one), reusing its storage, and encode_snapshot reuses
  // out's: a periodic snapshot that keeps both touches no new memory once they have grown (fresh
  // pages are what a large copy mostly costs). Neither may run while another thread uses `copy`.
  struct SnapshotCopy;
  void copy_snapshot(std::shared_ptr<SnapshotCopy>& copy) const;
  static void encode_snapshot(const SnapshotCopy& copy, std::vector<uint8_t>& out);
  // The tick and world time a copy was taken at.
  static uint64_t snapshot_tick(const SnapshotCopy& copy);
  static double snapshot_time(const SnapshotCopy& copy);

  // ---- threads -----------------------------------------------------------------------------------
  // Threads tick() runs on: the pool's size, or 1 without a pool.
  int threads() const;

  const WorldOptions& options() const { return options_; }

  struct Impl;  // characters, id slots, pose arenas (world/world_internal.h); public for the update kernels

 private:
  WorldOptions options_;
  std::vector<std::shared_ptr<const CharacterType>> types_;
  std::vector<Entity> entities_;
  std::vector<ShotResult> shot_results_;
  uint64_t tick_ = 0;
  double time_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace guff::world
