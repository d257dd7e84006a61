#pragma once
// The World's private parts, shared by world.cpp (spawn, views, tick), world_commands.cpp
// (entities and the command queue) and world_snapshot.cpp (save / load). Owned by the World's
// owner thread, except what tick() hands to its tasks (docs/processing.md "Per-character layout").

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

#include "guff/base/assert.h"
#include "guff/base/thread_pool.h"
#include "guff/playback/timing.h"
#include "guff/world/anim_state.h"
#include "guff/world/tick_cost.h"
#include "guff/world/world.h"
#include "world/slot_table.h"

namespace guff::world::detail {

// One character's whole mutable state except its poses. Trivially copyable: despawn moves it with
// a copy; snapshots write it field by field (world_snapshot.cpp).
struct CharacterState {
  CharacterId id = kNoId;
  float heading = 0.0f;
  Vec3 position{0.0f};
  double clock = 0.0;
  playback::Animator anim;
  behaviour::FsmState fsm;
  Aabb bounds;  // model-space bounds of the pose after the last tick
};
static_assert(std::is_trivially_copyable_v<CharacterState>);

inline Quat heading_rotation(float heading) {
  return Quat(std::cos(0.5f * heading), 0.0f, 0.0f, std::sin(0.5f * heading));
}

inline Transform world_of(const CharacterState& c) { return Transform{c.position, heading_rotation(c.heading)}; }

// What an observer at `fps` sees of a clock (World::sample_observed, World::anim_state): its
// quantised clock and how far before the clock that is (back < 1e-6 counts as the clock itself).
struct Observation {
  ObservedInfo info;
  double back = 0.0;
};
inline Observation observe(double clock, double fps, double fps_ref) {
  const playback::ObserverClock observer(fps, fps_ref);
  const int64_t m = observer.frame_index(clock);
  const double q = std::min(observer.reference_clock(m), clock);
  return {ObservedInfo{q, m, observer.factor()}, clock - q};
}

struct Command {
  enum class Kind : uint8_t { kMove, kFire, kDamage, kEvent, kForce, kTeleport };
  Kind kind = Kind::kMove;
  uint32_t id = kNoId;  // entity or character
  int32_t value = 0;    // hits, event index, state index
  float f = 0.0f;       // heading, range
  Vec3 v{0.0f};         // position, ray origin
  Vec3 dir{0.0f};
};
static_assert(std::is_trivially_copyable_v<Command>);
static_assert(std::is_trivially_copyable_v<Entity>);
static_assert(std::is_trivially_copyable_v<ShotResult>);

// What a character's frozen pose was sampled from (anim_state.h): the states of the ticks before
// its interruptions, newest first; depth 0 when not known (restored from a snapshot, or a longer
// chain than kMaxFreezeDepth): the replicated state then carries the pose. Kept beside
// CharacterState (not in it: snapshots do not hold it); read only while the blend is frozen.
struct FreezeRecord {
  int32_t depth = 0;
  AnimCore levels[kMaxFreezeDepth];
};
// An interruption froze the pose sampled from `before` (the animator before this tick's advance).
void record_freeze(FreezeRecord& r, const AnimCore& before);

// The characters of one type, in update order, and their pose arena.
struct Pool {
  std::shared_ptr<const CharacterType> type;
  size_t joints = 0;
  std::vector<CharacterState> chars;
  std::vector<Transform> poses;      // per character: local, model, frozen (3 * joints)
  std::vector<FreezeRecord> freeze;  // per character (tick() sizes it after a snapshot load)

  std::span<Transform> block(size_t i, int which) {
    GUFF_ASSERT(which >= 0 && which < 3 && (3 * i + size_t(which) + 1) * joints <= poses.size());
    return {poses.data() + (3 * i + size_t(which)) * joints, joints};
  }
  std::span<const Transform> block(size_t i, int which) const {
    GUFF_ASSERT(which >= 0 && which < 3 && (3 * i + size_t(which) + 1) * joints <= poses.size());
    return {poses.data() + (3 * i + size_t(which)) * joints, joints};
  }
};

// Per-thread scratch on its own cache lines.
struct alignas(64) Scratch {
  std::vector<Transform> pose;
  int transitions = 0;
  std::vector<int64_t> busy_ns;  // per pool: this thread's update time in the tick (sized by add_type)
};

// Poses, bounds of a character from its animator (after spawn, a tick or a restore).
void finish_pose(const CharacterType& type, CharacterState& c, std::span<Transform> local, std::span<Transform> model,
                 std::span<const Transform> frozen, std::span<Transform> scratch);

}  // namespace guff::world::detail

namespace guff::world {

struct World::Impl {
  using Pool = detail::Pool;
  using CharacterState = detail::CharacterState;

  explicit Impl(ThreadPool* external) : pool(external != nullptr ? *external : serial) {
    scratch.resize(size_t(pool.size()));
  }

  std::vector<Pool> pools;  // parallel to World::types_
  SlotTable slots;          // id -> (pool, index); generations and the free list
  EntityId next_entity = 1;
  std::vector<detail::Command> commands;
  std::vector<detail::Scratch> scratch;
  size_t max_joints = 0;
  // The last tick's measured cost per pool and the running estimate (guff/world/tick_cost.h);
  // sized by add_type, so tick() only writes them.
  std::vector<TypeTickCost> tick_costs;
  TickCostEstimator cost;
  ThreadPool serial{1};  // no worker thread: used when the World is given no pool
  ThreadPool& pool;

  // The current tick's inputs, read by every task.
  struct TickInputs {
    double dt = 0.0;
    uint64_t tick = 0;
    std::span<const Entity> entities;
    playback::BlendPolicy policy = playback::BlendPolicy::kInterrupt;
  } in;

  // A live character's slot, or null (unknown or stale id). The slot and the pool agree: a
  // mismatch would mean the table and the pools went out of step (a World bug).
  const SlotTable::Slot* find(CharacterId id) const {
    const SlotTable::Slot* s = slots.find(id);
    GUFF_ASSERT(s == nullptr ||
                (size_t(s->pool) < pools.size() && size_t(s->index) < pools[size_t(s->pool)].chars.size() &&
                 pools[size_t(s->pool)].chars[size_t(s->index)].id == id));
    return s;
  }
  CharacterState* state(CharacterId id) {
    const SlotTable::Slot* s = find(id);
    return s ? &pools[size_t(s->pool)].chars[size_t(s->index)] : nullptr;
  }
  const CharacterState* state(CharacterId id) const {
    const SlotTable::Slot* s = find(id);
    return s ? &pools[size_t(s->pool)].chars[size_t(s->index)] : nullptr;
  }
};

namespace detail {
// Applies the queued commands in order (world_commands.cpp); the first step of World::tick.
void apply_commands(World::Impl& w, std::vector<Entity>& entities, std::vector<ShotResult>& shot_results,
                    TickStats& stats);
}  // namespace detail

}  // namespace guff::world
