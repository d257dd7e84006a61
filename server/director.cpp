#include "director.h"

#include <cmath>
#include <string>

#include "auth.h"
#include "guff/wire/pose_codec.h"

namespace guff::server {

Result<bool> Director::populate(int soldiers) {
  // A dozen soldiers on a grid, facing different ways, half of them patrolling.
  for (int i = 0; i < soldiers; ++i) {
    world::SpawnParams p;
    p.position = Vec3(static_cast<float>((i % 4) * 250 - 375), static_cast<float>((i / 4) * 250 - 250), 0.0f);
    p.heading = static_cast<float>(i) * 0.9f;
    p.state = (i % 2 == 0) ? "patrol" : "idle";
    auto id = world_.spawn("soldier", p);
    if (!id.ok()) return id.error();
    owners_.set(*id, "");
  }
  enemy_ = world_.add_entity(world::EntityKind::kEnemy, Vec3(900.0f, 0.0f, 40.0f));
  return true;
}

void Director::step() {
  const double t = world_.time();
  // The enemy wanders a slow figure of eight through the soldiers' square, so they detect it,
  // raise their rifles and lose it again.
  const float x = static_cast<float>(600.0 * std::sin(t * 0.11));
  const float y = static_cast<float>(450.0 * std::sin(t * 0.22));
  world_.move_entity(enemy_, Vec3(x, y, 40.0f));
  world_.character_ids(ids_);
  if (t >= next_shot_ && !ids_.empty()) {
    next_shot_ = t + 2.0 + std::uniform_real_distribution<double>(0.0, 3.0)(rng_);
    const world::CharacterId target = ids_[rng_() % ids_.size()];
    const world::CharacterView v = world_.view(target);
    const Vec3 origin(x, y, 40.0f);
    world::Shot shot;
    shot.shooter = enemy_;
    shot.origin = origin;
    shot.direction = v.world.translation + Vec3(0.0f, 0.0f, 40.0f) - origin;
    world_.fire(shot);
  }
  // The dead lie still for a while, then a new soldier takes their place.
  for (world::CharacterId id : ids_) {
    const world::CharacterView v = world_.view(id);
    if (v.state != "death") continue;
    auto [it, fresh] = dead_since_.try_emplace(id, t);
    if (!fresh && t - it->second > 6.0) {
      const Vec3 p = v.world.translation;
      const float heading = net::heading_of(v.world.rotation);
      const std::string owner = owners_.owner(id);
      world_.despawn(id);
      owners_.erase(id);
      dead_since_.erase(it);
      world::SpawnParams params;
      params.position = p;
      params.heading = heading;
      params.state = "patrol";
      auto fresh_id = world_.spawn("soldier", params);
      if (fresh_id.ok()) owners_.set(*fresh_id, owner);
    }
  }
}

}  // namespace guff::server
