// World: spawn / despawn, views, observers, frames and the tick (world.h has the contract).
// Entities and the command queue are in world_commands.cpp, snapshots in world_snapshot.cpp.
#include "guff/world/world.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "guff/base/assert.h"
#include "guff/base/thread_pool.h"
#include "guff/behaviour/collision.h"
#include "guff/jobs/jobs.h"
#include "guff/playback/timing.h"
#include "guff/rig/clip.h"
#include "world/world_internal.h"

namespace guff::world {
namespace detail {

void finish_pose(const CharacterType& type, CharacterState& c, std::span<Transform> local, std::span<Transform> model,
                 std::span<const Transform> frozen, std::span<Transform> scratch) {
  const auto seqs = type.sequences();
  // The pose goes through sample_local_pose, as a client replicating the state samples it
  // (anim_state.h); the World's frozen side is its frozen-pose block.
  AnimState state;
  state.core = anim_core(c.anim);
  if (state.core.frozen) state.frozen_pose = frozen;
  // The World sized every span from the type: a job that refuses is a World bug, not bad input.
  const bool posed = sample_local_pose(seqs, state, local, scratch);
  GUFF_ASSERT(posed);
  const bool modelled = LocalToModelJob{&type.skeleton(), local, model}.run();
  GUFF_ASSERT(modelled);
  c.bounds = c.anim.bounds(seqs);
}

}  // namespace detail

namespace {

using detail::CharacterState;
using detail::finish_pose;
using detail::heading_rotation;
using detail::Pool;
using detail::Scratch;
using detail::world_of;

// Characters per task: small enough to balance two threads on a few hundred characters, large
// enough that the atomic hand-out costs nothing next to ~2 us of work per character.
constexpr int kChunk = 32;

// One character's tick: clocks, root motion, perception, FSM, transition, pose.
void update_character(const World::Impl& w, Pool& pool, size_t i, Scratch& s) {
  const CharacterType& type = *pool.type;
  const auto seqs = type.sequences();
  const behaviour::FsmDefinition& def = type.fsm();
  CharacterState& c = pool.chars[i];
  const std::span<Transform> local = pool.block(i, 0), model = pool.block(i, 1), frozen = pool.block(i, 2);
  const double frames = w.in.dt * type.fps_ref();
  // What `local` (the last pose) was sampled from, should a transition below freeze it.
  const AnimCore before = c.anim.blend.active ? anim_core(c.anim) : AnimCore{};

  const playback::AnimatorStep step = c.anim.advance(seqs, frames);
  c.clock += frames;
  // Root motion and positioning offsets are model-space; the heading turns them into the world.
  const Vec3 move = step.root_delta + step.folded_offset;
  if (move.x != 0.0f || move.y != 0.0f || move.z != 0.0f) c.position += rotate(heading_rotation(c.heading), move);

  behaviour::Perception seen;
  seen.clock = c.clock;
  const behaviour::Obb box = behaviour::make_obb(c.bounds, world_of(c));
  const float detect = def.params().detection_radius, near = def.params().attack_radius;
  for (const Entity& e : w.in.entities) {
    const float d2 = behaviour::distance_squared(box, e.position);
    seen.detected |= d2 <= detect * detect;
    seen.near |= d2 <= near * near;
  }
  if (c.fsm.dead && c.fsm.pending_hits > 0) c.fsm.pending_hits = 0;
  const behaviour::Decision d = behaviour::decide(def, c.fsm, seen, step, seqs);
  if (d.transition >= 0 || d.forced_state >= 0) {
    int32_t to = 0;
    playback::BlendParams params;
    if (d.transition >= 0) {
      const behaviour::TransitionDef& t = def.transitions()[size_t(d.transition)];
      to = t.to_sequence;
      params = t.blend;
    } else {
      to = def.states()[size_t(d.forced_state)].sequences[0];
      params.blend_frames = def.params().default_blend;
    }
    if (c.anim.begin(seqs, to, params, w.in.policy, local, frozen, d.at, d.transition)) {
      if (c.anim.blend.frozen) detail::record_freeze(pool.freeze[i], before);  // it interrupted a blend
      behaviour::enter(def, c.fsm, d, w.in.tick);
      ++s.transitions;
    }
  }
  finish_pose(type, c, local, model, frozen, s.pose);
}

struct TickTask {
  World::Impl* w;
};

void run_task(void* context, int task, int thread) {
  World::Impl& w = *static_cast<TickTask*>(context)->w;
  Scratch& s = w.scratch[size_t(thread)];
  // Tasks enumerate chunks pool after pool.
  size_t first = size_t(task) * kChunk;
  for (size_t pi = 0; pi < w.pools.size(); ++pi) {
    Pool& p = w.pools[pi];
    const size_t n = p.chars.size();
    if (first < n) {
      // Two clock reads per chunk (~32 characters of ~1 us each): the measured cost of the type.
      const auto t0 = std::chrono::steady_clock::now();
      const size_t end = std::min(n, first + kChunk);
      for (size_t i = first; i < end; ++i) update_character(w, p, i, s);
      s.busy_ns[pi] +=
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
      return;
    }
    first -= (n + kChunk - 1) / kChunk * kChunk;
  }
}

}  // namespace

World::World(WorldOptions options, ThreadPool* pool) : options_(options), impl_(std::make_unique<Impl>(pool)) {
  impl_->commands.reserve(options.command_capacity);
  shot_results_.reserve(options.command_capacity);
}

World::~World() = default;

int World::threads() const { return impl_->pool.size(); }

Result<bool> World::add_type(std::shared_ptr<const CharacterType> type) {
  if (!type) return Error{"", 0, 0, "null character type"};
  for (const auto& t : types_) {
    if (t == type) return true;
    if (t->name() == type->name()) return Error{type->name(), 0, 0, "a different type has this name"};
  }
  Pool p;
  p.type = type;
  p.joints = size_t(type->num_joints());
  impl_->pools.push_back(std::move(p));
  types_.push_back(std::move(type));
  impl_->max_joints = std::max(impl_->max_joints, size_t(types_.back()->num_joints()));
  for (Scratch& s : impl_->scratch) {
    s.pose.resize(impl_->max_joints);
    s.busy_ns.resize(impl_->pools.size(), 0);
  }
  impl_->tick_costs.resize(impl_->pools.size());
  impl_->cost.resize(impl_->pools.size());
  return true;
}

const CharacterType* World::find_type(std::string_view name) const {
  for (const auto& t : types_)
    if (t->name() == name) return t.get();
  return nullptr;
}

Result<CharacterId> World::spawn(std::string_view type_name, const SpawnParams& params) {
  size_t ti = 0;
  while (ti < types_.size() && types_[ti]->name() != type_name) ++ti;
  if (ti == types_.size()) return Error{std::string(type_name), 0, 0, "no character type of that name"};
  const CharacterType& type = *types_[ti];
  const behaviour::FsmDefinition& def = type.fsm();
  int32_t state = def.params().initial_state;
  if (!params.state.empty()) {
    state = def.find_state(params.state);
    if (state < 0) return Error{std::string(type_name), 0, 0, "no state \"" + std::string(params.state) + "\""};
  }
  Pool& pool = impl_->pools[ti];
  const size_t i = pool.chars.size();
  const CharacterId id = impl_->slots.acquire(static_cast<int32_t>(ti), static_cast<int32_t>(i));
  if (id == kNoId)
    return Error{std::string(type_name), 0, 0,
                 "this world already holds the maximum of " + std::to_string(kMaxCharacters) +
                     " live characters (kMaxCharacters); despawn some first"};
  CharacterState c;
  c.id = id;
  c.position = params.position;
  c.heading = params.heading;
  c.fsm.state = state;
  c.fsm.life = def.params().life;
  c.fsm.state_tick = tick_;
  c.anim.play(type.sequences(), def.states()[size_t(state)].sequences[0]);
  pool.chars.push_back(c);
  pool.poses.resize(pool.chars.size() * 3 * pool.joints);
  pool.freeze.resize(pool.chars.size());
  for (int b = 0; b < 3; ++b) {
    const auto bind = type.skeleton().bind_local();
    std::copy(bind.begin(), bind.end(), pool.block(i, b).begin());
  }
  finish_pose(type, pool.chars[i], pool.block(i, 0), pool.block(i, 1), pool.block(i, 2), impl_->scratch[0].pose);
  return c.id;
}

bool World::despawn(CharacterId id) {
  const SlotTable::Slot* l = impl_->find(id);
  if (l == nullptr) return false;
  Pool& pool = impl_->pools[size_t(l->pool)];
  const size_t i = size_t(l->index), last = pool.chars.size() - 1;
  if (i != last) {
    // Swap-remove: the last character takes the hole (its state and its pose block).
    pool.chars[i] = pool.chars[last];
    std::memmove(pool.block(i, 0).data(), pool.block(last, 0).data(), 3 * pool.joints * sizeof(Transform));
    if (last < pool.freeze.size()) pool.freeze[i] = pool.freeze[last];
    SlotTable::Slot* moved = impl_->slots.find(pool.chars[i].id);
    GUFF_ASSERT(moved != nullptr && size_t(moved->index) == last);
    moved->index = static_cast<int32_t>(i);
  }
  pool.chars.pop_back();
  pool.poses.resize(pool.chars.size() * 3 * pool.joints);  // keeps its capacity: no allocation
  pool.freeze.resize(std::min(pool.freeze.size(), pool.chars.size()));
  impl_->slots.release(id);
  return true;
}

bool World::contains(CharacterId id) const { return impl_->find(id) != nullptr; }

size_t World::num_characters(size_t type) const {
  return type < impl_->pools.size() ? impl_->pools[type].chars.size() : 0;
}

std::span<const TypeTickCost> World::last_tick_costs() const { return impl_->tick_costs; }

const TickCostEstimator& World::cost_estimate() const { return impl_->cost; }

size_t World::num_characters() const {
  size_t n = 0;
  for (const Pool& p : impl_->pools) n += p.chars.size();
  return n;
}

void World::character_ids(std::vector<CharacterId>& out) const {
  out.clear();
  for (const Pool& p : impl_->pools)
    for (const CharacterState& c : p.chars) out.push_back(c.id);
}

CharacterView World::view(CharacterId id) const {
  CharacterView v;
  const SlotTable::Slot* l = impl_->find(id);
  if (l == nullptr) return v;
  const Pool& pool = impl_->pools[size_t(l->pool)];
  const CharacterState& c = pool.chars[size_t(l->index)];
  const CharacterType& type = *pool.type;
  const auto seqs = type.sequences();
  v.id = id;
  v.type = &type;
  v.state = type.fsm().state_name(c.fsm.state);
  v.sequence = seqs[size_t(c.anim.current.sequence)].name();
  v.frame = c.anim.current.frame;
  v.keyframe = c.anim.current.keyframe(seqs[size_t(c.anim.current.sequence)]);
  if (c.anim.blend.active) {
    v.following = seqs[size_t(c.anim.following.sequence)].name();
    v.following_frame = c.anim.following.frame;
    v.blend_weight = c.anim.blend.weight();
    v.vertex_blend = c.anim.blend.params.vertices;
  }
  v.ended = c.anim.current.ended;
  v.life = c.fsm.life;
  v.clock = c.clock;
  v.state_tick = c.fsm.state_tick;
  v.world = world_of(c);
  v.bounds = c.bounds;
  v.local = pool.block(size_t(l->index), 0);
  v.model = pool.block(size_t(l->index), 1);
  return v;
}

TickStats World::tick(double dt) {
  const auto started = std::chrono::steady_clock::now();
  Impl& w = *impl_;
  TickStats stats;
  shot_results_.clear();
  // Commands, serially and in order: everything that joins characters happens here.
  detail::apply_commands(w, entities_, shot_results_, stats);
  w.commands.clear();
  ++tick_;
  w.in.dt = std::max(dt, 0.0);
  w.in.tick = tick_;
  w.in.entities = entities_;
  w.in.policy = options_.policy;
  for (Scratch& s : w.scratch) {
    s.transitions = 0;
    std::fill(s.busy_ns.begin(), s.busy_ns.end(), 0);
  }
  for (Pool& p : w.pools) p.freeze.resize(p.chars.size());  // a no-op but after a snapshot load
  int tasks = 0;
  for (const Pool& p : w.pools) tasks += static_cast<int>((p.chars.size() + kChunk - 1) / kChunk);
  TickTask task{&w};
  w.pool.run(tasks, run_task, &task);
  time_ += w.in.dt;
  stats.tick = tick_;
  stats.characters = static_cast<int>(num_characters());
  for (const Scratch& s : w.scratch) stats.transitions += s.transitions;
  for (size_t pi = 0; pi < w.pools.size(); ++pi) {
    TypeTickCost& c = w.tick_costs[pi];
    c.characters = static_cast<uint32_t>(w.pools[pi].chars.size());
    c.busy_ns = 0;
    for (const Scratch& s : w.scratch) c.busy_ns += s.busy_ns[pi];
  }
  const int64_t wall =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - started).count();
  w.cost.observe(wall, w.tick_costs);
  return stats;
}

bool World::sample_observed(CharacterId id, double fps, ObserveScratch& scratch, std::span<Transform> local_out,
                            std::span<Transform> model_out, ObservedInfo* info) const {
  const SlotTable::Slot* l = impl_->find(id);
  if (l == nullptr) return false;
  const Pool& pool = impl_->pools[size_t(l->pool)];
  const CharacterState& c = pool.chars[size_t(l->index)];
  const CharacterType& type = *pool.type;
  if (local_out.size() < pool.joints || (!model_out.empty() && model_out.size() < pool.joints)) return false;
  const detail::Observation seen = detail::observe(c.clock, fps, type.fps_ref());
  if (seen.back < 1e-6) {
    const auto local = pool.block(size_t(l->index), 0);
    std::copy(local.begin(), local.end(), local_out.begin());
  } else {
    // The clocks `back` frames earlier, through sample_local_pose like the tick's own pose.
    if (scratch.pose.size() < pool.joints) scratch.pose.resize(pool.joints);
    AnimState state;
    state.core = anim_core(c.anim);
    state.back = seen.back;
    if (state.core.frozen) state.frozen_pose = pool.block(size_t(l->index), 2);
    sample_local_pose(type.sequences(), state, local_out, scratch.pose);
  }
  if (!model_out.empty()) LocalToModelJob{&type.skeleton(), local_out, model_out}.run();
  if (info != nullptr) *info = seen.info;
  return true;
}

bool World::skin(CharacterId id, double fps, std::span<Vec3> out, SkinScratch& s) const {
  const SlotTable::Slot* l = impl_->find(id);
  if (l == nullptr) return false;
  const Pool& pool = impl_->pools[size_t(l->pool)];
  const CharacterState& c = pool.chars[size_t(l->index)];
  const CharacterType& type = *pool.type;
  const Mesh* mesh = type.mesh();
  if (mesh == nullptr || out.size() < size_t(mesh->num_vertices())) return false;
  const size_t joints = pool.joints, nv = size_t(mesh->num_vertices());
  for (auto* v : {&s.local_a, &s.local_b, &s.model_a, &s.model_b})
    if (v->size() < joints) v->resize(joints);
  if (s.palette.size() < joints) s.palette.resize(joints);
  if (s.vertices.size() < nv) s.vertices.resize(nv);
  double back = 0.0;
  if (fps > 0.0) {
    const playback::ObserverClock observer(fps, type.fps_ref());
    back = c.clock - std::min(observer.reference_clock(observer.frame_index(c.clock)), c.clock);
    if (back < 1e-6) back = 0.0;
  }
  const auto seqs = type.sequences();
  const auto frozen = pool.block(size_t(l->index), 2);
  if (c.anim.blend.active && c.anim.blend.params.vertices) {
    const float t = c.anim.evaluate_sides(seqs, frozen, s.local_a, s.local_b, back);
    if (t < 0.0f) return false;
    LocalToModelJob{&type.skeleton(), std::span(s.local_a).first(joints), std::span(s.model_a).first(joints)}.run();
    LocalToModelJob{&type.skeleton(), std::span(s.local_b).first(joints), std::span(s.model_b).first(joints)}.run();
    return playback::crossfade_vertices(*mesh, std::span(s.model_a).first(joints), std::span(s.model_b).first(joints),
                                        t, s.palette, s.vertices, out.first(nv));
  }
  std::span<const Transform> model = pool.block(size_t(l->index), 1);
  if (back > 0.0) {
    c.anim.evaluate(seqs, frozen, s.local_b, std::span(s.local_a).first(joints), back);
    LocalToModelJob{&type.skeleton(), std::span(s.local_a).first(joints), std::span(s.model_a).first(joints)}.run();
    model = std::span(s.model_a).first(joints);
  }
  return SkinJob{mesh, model, std::span(s.palette).first(joints), out.first(nv), {}}.run();
}

void World::copy_frame(WorldFrame& out) const {
  out.tick = tick_;
  out.time = time_;
  out.characters.clear();
  size_t total = 0;
  for (const Pool& p : impl_->pools) total += p.chars.size() * p.joints;
  out.local.resize(total);
  out.model.resize(total);
  size_t offset = 0;
  for (const Pool& p : impl_->pools)
    for (size_t i = 0; i < p.chars.size(); ++i) {
      const CharacterState& c = p.chars[i];
      WorldFrame::Character f;
      f.id = c.id;
      f.type = p.type.get();
      f.state = static_cast<uint16_t>(c.fsm.state);
      f.sequence = static_cast<uint16_t>(c.anim.current.sequence);
      f.following = static_cast<int16_t>(c.anim.blend.active ? c.anim.following.sequence : -1);
      f.life = c.fsm.life;
      f.frame = c.anim.current.frame;
      f.blend_weight = c.anim.blend.weight();
      f.world = world_of(c);
      f.offset = static_cast<uint32_t>(offset);
      f.joints = static_cast<uint32_t>(p.joints);
      const auto local = p.block(i, 0), model = p.block(i, 1);
      std::copy(local.begin(), local.end(), out.local.begin() + static_cast<std::ptrdiff_t>(offset));
      std::copy(model.begin(), model.end(), out.model.begin() + static_cast<std::ptrdiff_t>(offset));
      offset += p.joints;
      out.characters.push_back(f);
    }
}

}  // namespace guff::world
