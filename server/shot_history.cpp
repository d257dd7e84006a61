#include "shot_history.h"

#include "rpc_validation.h"

namespace guff::server {

void ShotHistory::record(const world::World& world) {
  const double now = world.time();
  while (!shots_.empty() && (shots_.size() > kMaxShots || now - shots_.front().time > kSeconds)) shots_.pop_front();
  for (const world::ShotResult& r : world.shot_results()) {
    Vec3 origin(0.0f);
    for (const world::Entity& e : world.entities())
      if (e.id == r.shooter) origin = e.position;
    shots_.push_back({world.tick_count(), now, r.shooter, r.hit, r.distance, origin});
    if (shots_.size() > kMaxShots) shots_.pop_front();
  }
}

void ShotHistory::fill(guff::v1::Snapshot& out) const {
  for (const Shot& s : shots_) {
    guff::v1::ShotSummary* o = out.add_shots();
    o->set_tick(s.tick);
    o->set_shooter(s.shooter);
    o->set_hit(s.hit);
    o->set_distance(s.distance);
    set_vec(o->mutable_origin(), s.origin);
  }
}

}  // namespace guff::server
