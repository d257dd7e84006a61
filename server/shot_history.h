#pragma once
// The shots of the last few seconds, for GetSnapshot (Snapshot.shots) and so for the browser
// viewer, which draws them: a shot lives one tick in the World (World::shot_results), too short
// for a client that polls. Bounded: at most kMaxShots shots, none older than kSeconds.
// io thread only (record() after each tick, fill() from GetSnapshot's work on the io thread).

#include <cstdint>
#include <deque>

#include "guff/base/math.h"
#include "guff/v1/guff.pb.h"
#include "guff/world/world.h"

namespace guff::server {

class ShotHistory {
 public:
  static constexpr size_t kMaxShots = 64;
  static constexpr double kSeconds = 3.0;

  // The last tick's shots (World::shot_results), each with its shooter's position now.
  void record(const world::World& world);
  // Appends the recorded shots to `out.shots`, oldest first.
  void fill(guff::v1::Snapshot& out) const;

 private:
  struct Shot {
    uint64_t tick;
    double time;
    world::EntityId shooter;
    world::CharacterId hit;
    float distance;
    Vec3 origin;
  };
  std::deque<Shot> shots_;
};

}  // namespace guff::server
