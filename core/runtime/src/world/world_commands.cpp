// World: entities and the command queue (world.h "commands"). Commands are queued by the owner
// and applied in order by apply_commands at the start of the next tick, before any character
// updates; a command naming a character that is gone by then (despawned: its id is stale) does
// nothing.
#include <algorithm>

#include "guff/behaviour/collision.h"
#include "guff/world/world.h"
#include "world/world_internal.h"

namespace guff::world {

using detail::CharacterState;
using detail::Command;
using detail::Pool;
using detail::world_of;

namespace {

bool entity_in_use(const std::vector<Entity>& entities, EntityId id) {
  return std::any_of(entities.begin(), entities.end(), [id](const Entity& e) { return e.id == id; });
}

// The index of a state or event name (find: FsmDefinition::find_state or find_event) in the FSM of
// id's type; -1 when the name is unknown or id names no live character.
int32_t fsm_index(const World::Impl& w, CharacterId id,
                  int32_t (behaviour::FsmDefinition::*find)(std::string_view) const, std::string_view name) {
  const SlotTable::Slot* l = w.find(id);
  return l == nullptr ? -1 : (w.pools[size_t(l->pool)].type->fsm().*find)(name);
}

}  // namespace

EntityId World::add_entity(EntityKind kind, Vec3 position) {
  // The counter only wraps after 2^32 - 1 entities; it then skips 0 (kNoId) and ids in use, so
  // live ids stay unique (world.h). The scan is over the live entities, which are few.
  EntityId id = kNoId;
  do {
    id = impl_->next_entity++;
    if (impl_->next_entity == kNoId) impl_->next_entity = 1;
  } while (id == kNoId || entity_in_use(entities_, id));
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
  if (!entity_in_use(entities_, id)) return false;
  impl_->commands.push_back({.kind = Command::Kind::kMove, .id = id, .v = position});
  return true;
}

bool World::fire(const Shot& shot) {
  // A shot is by an entity of this world or by nobody (kNoId); an unknown shooter queues nothing.
  if (shot.shooter != kNoId && !entity_in_use(entities_, shot.shooter)) return false;
  impl_->commands.push_back(
      {.kind = Command::Kind::kFire, .id = shot.shooter, .f = shot.range, .v = shot.origin, .dir = shot.direction});
  return true;
}

bool World::damage(CharacterId id, int hits) {
  if (!contains(id) || hits <= 0) return false;
  impl_->commands.push_back({.kind = Command::Kind::kDamage, .id = id, .value = hits});
  return true;
}

bool World::send_event(CharacterId id, std::string_view event) {
  const int32_t e = fsm_index(*impl_, id, &behaviour::FsmDefinition::find_event, event);
  if (e < 0 || e >= 32) return false;
  impl_->commands.push_back({.kind = Command::Kind::kEvent, .id = id, .value = e});
  return true;
}

bool World::force_state(CharacterId id, std::string_view state) {
  const int32_t s = fsm_index(*impl_, id, &behaviour::FsmDefinition::find_state, state);
  if (s < 0) return false;
  impl_->commands.push_back({.kind = Command::Kind::kForce, .id = id, .value = s});
  return true;
}

bool World::set_transform(CharacterId id, Vec3 position, float heading) {
  if (!contains(id)) return false;
  impl_->commands.push_back({.kind = Command::Kind::kTeleport, .id = id, .f = heading, .v = position});
  return true;
}

namespace detail {

void apply_commands(World::Impl& w, std::vector<Entity>& entities, std::vector<ShotResult>& shot_results,
                    TickStats& stats) {
  for (const Command& cmd : w.commands) {
    switch (cmd.kind) {
      case Command::Kind::kMove:
        for (Entity& e : entities)
          if (e.id == cmd.id) e.position = cmd.v;
        break;
      case Command::Kind::kFire: {
        ShotResult r;
        r.shooter = cmd.id;
        CharacterState* best = nullptr;
        for (Pool& p : w.pools)
          for (CharacterState& c : p.chars) {
            float s = 0.0f;
            if (!behaviour::intersects_ray(behaviour::make_obb(c.bounds, world_of(c)), cmd.v, cmd.dir, cmd.f, &s))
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
        shot_results.push_back(r);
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
}

}  // namespace detail
}  // namespace guff::world
