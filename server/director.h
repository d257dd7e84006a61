#pragma once
// The demo director (guffd --demo): a grid of sample soldiers, half of them patrolling, and an
// enemy that wanders a figure of eight through them, shoots one now and then, and lets the dead
// lie for a while before a new soldier takes their place. io thread only (it drives the World).

#include <random>
#include <unordered_map>
#include <vector>

#include "guff/base/result.h"
#include "guff/world/world.h"

namespace guff::server {

class Ownership;

class Director {
 public:
  Director(world::World& world, Ownership& owners) : world_(world), owners_(owners) {}

  // Spawns `soldiers` soldiers on a grid and the enemy.
  Result<bool> populate(int soldiers);
  // Before each tick: moves the enemy, maybe fires, replaces the long dead.
  void step();

 private:
  world::World& world_;
  Ownership& owners_;
  world::EntityId enemy_ = world::kNoId;
  std::mt19937 rng_{7};
  double next_shot_ = 3.0;
  std::unordered_map<world::CharacterId, double> dead_since_;
  std::vector<world::CharacterId> ids_;
};

}  // namespace guff::server
