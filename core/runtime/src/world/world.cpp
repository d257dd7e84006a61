#include "guff/world/world.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <type_traits>

#include "guff/behaviour/collision.h"
#include "guff/jobs/jobs.h"
#include "guff/playback/timing.h"
#include "guff/rig/clip.h"
#include "world/snapshot_codec.h"
#include "guff/base/thread_pool.h"

namespace guff::world {
namespace {

// Characters per task: small enough to balance two threads on a few hundred characters, large
// enough that the atomic hand-out costs nothing next to ~2 us of work per character.
constexpr int kChunk = 32;

// One character's whole mutable state except its poses. Trivially copyable: snapshots write it
// as bytes, despawn moves it with a copy.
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

Quat heading_rotation(float heading) {
  return Quat(std::cos(0.5f * heading), 0.0f, 0.0f, std::sin(0.5f * heading));
}

Transform world_of(const CharacterState& c) { return Transform{c.position, heading_rotation(c.heading)}; }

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

struct Pool {
  std::shared_ptr<const CharacterType> type;
  size_t joints = 0;
  std::vector<CharacterState> chars;
  std::vector<Transform> poses;  // per character: local, model, frozen (3 * joints)

  std::span<Transform> block(size_t i, int which) {
    return {poses.data() + (3 * i + size_t(which)) * joints, joints};
  }
  std::span<const Transform> block(size_t i, int which) const {
    return {poses.data() + (3 * i + size_t(which)) * joints, joints};
  }
};

struct Location {
  int32_t pool = -1;
  int32_t index = -1;
};

// Per-thread scratch on its own cache lines.
struct alignas(64) Scratch {
  std::vector<Transform> pose;
  int transitions = 0;
};

}  // namespace

struct World::Impl {
  explicit Impl(ThreadPool* external) : pool(external != nullptr ? *external : serial) {
    scratch.resize(size_t(pool.size()));
  }

  std::vector<Pool> pools;      // parallel to World::types_
  std::vector<Location> by_id;  // indexed by id
  CharacterId next_id = 1;
  EntityId next_entity = 1;
  std::vector<Command> commands;
  std::vector<Scratch> scratch;
  size_t max_joints = 0;
  ThreadPool serial{1};  // no worker thread: used when the World is given no pool
  ThreadPool& pool;

  // The current tick's inputs, read by every task.
  struct TickInputs {
    double dt = 0.0;
    uint64_t tick = 0;
    std::span<const Entity> entities;
    playback::BlendPolicy policy = playback::BlendPolicy::kInterrupt;
  } in;

  const Location* find(CharacterId id) const {
    if (id == kNoId || id >= by_id.size() || by_id[id].pool < 0) return nullptr;
    return &by_id[id];
  }
  CharacterState* state(CharacterId id) {
    const Location* l = find(id);
    return l ? &pools[size_t(l->pool)].chars[size_t(l->index)] : nullptr;
  }
};

namespace {

// Poses, bounds of a character from its animator (after spawn, a tick or a restore).
void finish_pose(const CharacterType& type, CharacterState& c, std::span<Transform> local,
                 std::span<Transform> model, std::span<const Transform> frozen,
                 std::span<Transform> scratch) {
  const auto seqs = type.sequences();
  c.anim.evaluate(seqs, frozen, scratch, local);
  LocalToModelJob{&type.skeleton(), local, model}.run();
  c.bounds = c.anim.bounds(seqs);
}

// One character's tick: clocks, root motion, perception, FSM, transition, pose.
void update_character(const World::Impl& w, Pool& pool, size_t i, Scratch& s) {
  const CharacterType& type = *pool.type;
  const auto seqs = type.sequences();
  const behaviour::FsmDefinition& def = type.fsm();
  CharacterState& c = pool.chars[i];
  const std::span<Transform> local = pool.block(i, 0), model = pool.block(i, 1), frozen = pool.block(i, 2);
  const double frames = w.in.dt * type.fps_ref();

  const playback::AnimatorStep step = c.anim.advance(seqs, frames);
  c.clock += frames;
  // Root motion and positioning offsets are model-space; the heading turns them into the world.
  const Vec3 move = step.root_delta + step.folded_offset;
  if (move.x != 0.0f || move.y != 0.0f || move.z != 0.0f)
    c.position += rotate(heading_rotation(c.heading), move);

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
  for (Pool& p : w.pools) {
    const size_t n = p.chars.size();
    if (first < n) {
      const size_t end = std::min(n, first + kChunk);
      for (size_t i = first; i < end; ++i) update_character(w, p, i, s);
      return;
    }
    first -= (n + kChunk - 1) / kChunk * kChunk;
  }
}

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

constexpr char kMagic[8] = {'G', 'U', 'F', 'F', 'S', 'N', 'P', '1'};
// 2: the canonical field-by-field codec (1 wrote records raw, padding included).
constexpr uint32_t kVersion = 2;

}  // namespace

World::World(WorldOptions options, ThreadPool* pool) : options_(options), impl_(std::make_unique<Impl>(pool)) {
  impl_->commands.reserve(options.command_capacity);
  shot_results_.reserve(options.command_capacity);
  impl_->by_id.push_back({});  // id 0 is "none"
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
  for (Scratch& s : impl_->scratch) s.pose.resize(impl_->max_joints);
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
    if (state < 0)
      return Error{std::string(type_name), 0, 0, "no state \"" + std::string(params.state) + "\""};
  }
  if (impl_->next_id >= kMaxCharacterIds)
    return Error{std::string(type_name), 0, 0,
                 "this world has used all " + std::to_string(kMaxCharacterIds - 1) + " character ids"};
  Pool& pool = impl_->pools[ti];
  CharacterState c;
  c.id = impl_->next_id++;
  c.position = params.position;
  c.heading = params.heading;
  c.fsm.state = state;
  c.fsm.life = def.params().life;
  c.fsm.state_tick = tick_;
  c.anim.play(type.sequences(), def.states()[size_t(state)].sequences[0]);
  pool.chars.push_back(c);
  pool.poses.resize(pool.chars.size() * 3 * pool.joints);
  const size_t i = pool.chars.size() - 1;
  for (int b = 0; b < 3; ++b) {
    const auto bind = type.skeleton().bind_local();
    std::copy(bind.begin(), bind.end(), pool.block(i, b).begin());
  }
  finish_pose(type, pool.chars[i], pool.block(i, 0), pool.block(i, 1), pool.block(i, 2),
              impl_->scratch[0].pose);
  impl_->by_id.push_back({static_cast<int32_t>(ti), static_cast<int32_t>(i)});
  return c.id;
}

bool World::despawn(CharacterId id) {
  const Location* l = impl_->find(id);
  if (l == nullptr) return false;
  const Location at = *l;
  Pool& pool = impl_->pools[size_t(at.pool)];
  const size_t i = size_t(at.index), last = pool.chars.size() - 1;
  if (i != last) {
    // Swap-remove: the last character takes the hole (its state and its pose block).
    pool.chars[i] = pool.chars[last];
    std::memmove(pool.block(i, 0).data(), pool.block(last, 0).data(), 3 * pool.joints * sizeof(Transform));
    impl_->by_id[pool.chars[i].id].index = static_cast<int32_t>(i);
  }
  pool.chars.pop_back();
  pool.poses.resize(pool.chars.size() * 3 * pool.joints);
  impl_->by_id[id] = {};
  return true;
}

bool World::contains(CharacterId id) const { return impl_->find(id) != nullptr; }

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
  const Location* l = impl_->find(id);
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

EntityId World::add_entity(EntityKind kind, Vec3 position) {
  const EntityId id = impl_->next_entity++;
  entities_.push_back({id, kind, position});
  return id;
}

bool World::remove_entity(EntityId id) {
  for (size_t i = 0; i < entities_.size(); ++i)
    if (entities_[i].id == id) {
      entities_.erase(entities_.begin() + static_cast<std::ptrdiff_t>(i));
      return true;
    }
  return false;
}

bool World::move_entity(EntityId id, Vec3 position) {
  for (const Entity& e : entities_)
    if (e.id == id) {
      Command c;
      c.kind = Command::Kind::kMove;
      c.id = id;
      c.v = position;
      impl_->commands.push_back(c);
      return true;
    }
  return false;
}

bool World::fire(const Shot& shot) {
  Command c;
  c.kind = Command::Kind::kFire;
  c.id = shot.shooter;
  c.v = shot.origin;
  c.dir = shot.direction;
  c.f = shot.range;
  impl_->commands.push_back(c);
  return true;
}

bool World::damage(CharacterId id, int hits) {
  if (!contains(id) || hits <= 0) return false;
  Command c;
  c.kind = Command::Kind::kDamage;
  c.id = id;
  c.value = hits;
  impl_->commands.push_back(c);
  return true;
}

bool World::send_event(CharacterId id, std::string_view event) {
  const Location* l = impl_->find(id);
  if (l == nullptr) return false;
  const int32_t e = impl_->pools[size_t(l->pool)].type->fsm().find_event(event);
  if (e < 0 || e >= 32) return false;
  Command c;
  c.kind = Command::Kind::kEvent;
  c.id = id;
  c.value = e;
  impl_->commands.push_back(c);
  return true;
}

bool World::force_state(CharacterId id, std::string_view state) {
  const Location* l = impl_->find(id);
  if (l == nullptr) return false;
  const int32_t s = impl_->pools[size_t(l->pool)].type->fsm().find_state(state);
  if (s < 0) return false;
  Command c;
  c.kind = Command::Kind::kForce;
  c.id = id;
  c.value = s;
  impl_->commands.push_back(c);
  return true;
}

bool World::set_transform(CharacterId id, Vec3 position, float heading) {
  if (!contains(id)) return false;
  Command c;
  c.kind = Command::Kind::kTeleport;
  c.id = id;
  c.v = position;
  c.f = heading;
  impl_->commands.push_back(c);
  return true;
}

TickStats World::tick(double dt) {
  Impl& w = *impl_;
  TickStats stats;
  shot_results_.clear();
  // Commands, serially and in order: everything that joins characters happens here.
  for (const Command& cmd : w.commands) {
    switch (cmd.kind) {
      case Command::Kind::kMove:
        for (Entity& e : entities_)
          if (e.id == cmd.id) e.position = cmd.v;
        break;
      case Command::Kind::kFire: {
        ShotResult r;
        r.shooter = cmd.id;
        CharacterState* best = nullptr;
        for (Pool& p : w.pools)
          for (CharacterState& c : p.chars) {
            float s = 0.0f;
            if (!behaviour::intersects_ray(behaviour::make_obb(c.bounds, world_of(c)), cmd.v, cmd.dir, cmd.f,
                                           &s))
              continue;
            if (best == nullptr || s < r.distance || (s == r.distance && c.id < best->id)) {
              best = &c;
              r.distance = s;
            }
          }
        if (best != nullptr) {
          r.hit = best->id;
          ++best->fsm.pending_hits;
          ++stats.hits;
        }
        shot_results_.push_back(r);
        break;
      }
      case Command::Kind::kDamage:
        if (CharacterState* c = w.state(cmd.id)) c->fsm.pending_hits += cmd.value;
        break;
      case Command::Kind::kEvent:
        if (CharacterState* c = w.state(cmd.id)) c->fsm.custom_events |= 1u << cmd.value;
        break;
      case Command::Kind::kForce:
        if (CharacterState* c = w.state(cmd.id)) c->fsm.forced_state = cmd.value;
        break;
      case Command::Kind::kTeleport:
        if (CharacterState* c = w.state(cmd.id)) {
          c->position = cmd.v;
          c->heading = cmd.f;
        }
        break;
    }
  }
  w.commands.clear();
  ++tick_;
  w.in.dt = std::max(dt, 0.0);
  w.in.tick = tick_;
  w.in.entities = entities_;
  w.in.policy = options_.policy;
  for (Scratch& s : w.scratch) s.transitions = 0;
  int tasks = 0;
  for (const Pool& p : w.pools) tasks += static_cast<int>((p.chars.size() + kChunk - 1) / kChunk);
  TickTask task{&w};
  w.pool.run(tasks, run_task, &task);
  time_ += w.in.dt;
  stats.tick = tick_;
  stats.characters = static_cast<int>(num_characters());
  for (const Scratch& s : w.scratch) stats.transitions += s.transitions;
  return stats;
}

bool World::sample_observed(CharacterId id, double fps, ObserveScratch& scratch, std::span<Transform> local_out,
                            std::span<Transform> model_out, ObservedInfo* info) const {
  const Location* l = impl_->find(id);
  if (l == nullptr) return false;
  const Pool& pool = impl_->pools[size_t(l->pool)];
  const CharacterState& c = pool.chars[size_t(l->index)];
  const CharacterType& type = *pool.type;
  if (local_out.size() < pool.joints || (!model_out.empty() && model_out.size() < pool.joints)) return false;
  const playback::ObserverClock observer(fps, type.fps_ref());
  const int64_t m = observer.frame_index(c.clock);
  const double q = std::min(observer.reference_clock(m), c.clock);
  const double back = c.clock - q;
  if (back < 1e-6) {
    const auto local = pool.block(size_t(l->index), 0);
    std::copy(local.begin(), local.end(), local_out.begin());
  } else {
    if (scratch.pose.size() < pool.joints) scratch.pose.resize(pool.joints);
    c.anim.evaluate(type.sequences(), pool.block(size_t(l->index), 2), scratch.pose, local_out,
                    back);
  }
  if (!model_out.empty()) LocalToModelJob{&type.skeleton(), local_out, model_out}.run();
  if (info != nullptr) *info = ObservedInfo{q, m, observer.factor()};
  return true;
}

bool World::skin(CharacterId id, double fps, std::span<Vec3> out, SkinScratch& s) const {
  const Location* l = impl_->find(id);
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
    return playback::crossfade_vertices(*mesh, std::span(s.model_a).first(joints),
                                        std::span(s.model_b).first(joints), t, s.palette, s.vertices,
                                        out.first(nv));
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

std::vector<uint8_t> World::save_snapshot_bytes() const {
  snapshot::Writer w;
  w.raw(kMagic, sizeof kMagic);
  w(kVersion);
  w(tick_)(time_)(impl_->next_id)(impl_->next_entity);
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

namespace {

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
  if (!finite(b.elapsed) || b.elapsed < 0.0 || b.params.blend_frames < 0 || !finite(b.offset) ||
      b.transition < -1 || b.transition >= int32_t(fsm.transitions().size()))
    return "blend out of range";
  if (c.fsm.state < 0 || size_t(c.fsm.state) >= fsm.states().size() || c.fsm.forced_state < -1 ||
      c.fsm.forced_state >= int32_t(fsm.states().size()) || c.fsm.pending_hits < 0 ||
      !finite(c.fsm.last_threat))
    return "FSM state out of range";
  if (!finite(c.position) || !std::isfinite(c.heading) || !finite(c.clock))
    return "transform or clock not finite";
  return nullptr;
}

}  // namespace

Result<bool> World::load_snapshot_bytes(std::span<const uint8_t> bytes) {
  snapshot::Reader r(bytes);
  const auto bad = [&r](const std::string& what) {
    return Error{"snapshot", 0, 0, what + " (at byte " + std::to_string(r.at()) + ")"};
  };
  char magic[8];
  uint32_t version = 0;
  if (!r.raw(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
    return bad("not a Guff snapshot (bad magic)");
  if (!r(version).ok || version != kVersion)
    return bad("unsupported snapshot version " + std::to_string(version) + " (this build reads " +
               std::to_string(kVersion) + ")");
  uint64_t tick = 0;
  double time = 0.0;
  CharacterId next_id = 0;
  EntityId next_entity = 0;
  std::vector<Entity> entities;
  std::vector<Command> commands;
  std::vector<ShotResult> shots;
  uint64_t npools = 0;
  r(tick)(time)(next_id)(next_entity);
  r.array(entities);
  r.array(commands);
  r.array(shots);
  r(npools);
  if (!r.ok) return bad("truncated or damaged header");
  if (next_id == 0 || next_id > kMaxCharacterIds || next_entity == 0 || !std::isfinite(time) || npools > types_.size())
    return bad("invalid header");
  for (const Entity& e : entities)
    if (e.id == kNoId || e.id >= next_entity || uint8_t(e.kind) > 1 || !finite(e.position))
      return bad("invalid entity record");
  for (const Command& c : commands)
    if (uint8_t(c.kind) > uint8_t(Command::Kind::kTeleport)) return bad("invalid queued command");
  std::vector<Pool> pools(impl_->pools.size());
  for (size_t i = 0; i < pools.size(); ++i) {
    pools[i].type = impl_->pools[i].type;
    pools[i].joints = impl_->pools[i].joints;
  }
  std::vector<Location> by_id(next_id);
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
    if (!r.array(p.chars, next_id) || !r.array(p.poses)) return bad("truncated snapshot");
    if (p.poses.size() != p.chars.size() * 3 * p.joints)
      return bad("pose data does not match the characters");
    for (size_t i = 0; i < p.chars.size(); ++i) {
      const CharacterState& c = p.chars[i];
      if (c.id == kNoId || c.id >= next_id || by_id[c.id].pool >= 0)
        return bad("invalid or repeated character id");
      if (const char* why = check_record(c, *p.type))
        return bad("character " + std::to_string(c.id) + ": " + why);
      by_id[c.id] = {static_cast<int32_t>(ti), static_cast<int32_t>(i)};
    }
  }
  if (r.left() != 0) return bad("trailing bytes after the snapshot");
  tick_ = tick;
  time_ = time;
  entities_ = std::move(entities);
  shot_results_ = std::move(shots);
  impl_->commands = std::move(commands);
  impl_->commands.reserve(options_.command_capacity);
  impl_->next_id = next_id;
  impl_->next_entity = next_entity;
  impl_->pools = std::move(pools);
  impl_->by_id = std::move(by_id);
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
