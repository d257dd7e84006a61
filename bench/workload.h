#pragma once
// Benchmark workloads: W1 (the standard synthetic character), the sample soldier and Bob.

#include <memory>
#include <string>
#include <vector>

#include "guff/rig/model.h"
#include "guff/world/world.h"

namespace guff::bench {

struct Workload {
  std::string name;
  Model model;
  std::shared_ptr<const Clip> a;  // the clip most benchmarks sample
  std::shared_ptr<const Clip> b;  // the second clip blended in character_frame
};

// W1: 100 joints, parent of joint i is (i - 1) / 2; one 2 s clip at 24 fps with every joint
// animated in rotation and translation; a 5,000-vertex mesh with 4 weights per vertex.
// Deterministic (fixed-seed generator).
Workload make_w1();

// n "soldier"s (a type the world already has) on a grid 120 units apart, 100 to a row, every
// other one idle, the rest on patrol. tick_every > 0: the world ticks by dt after every
// tick_every-th spawn, so that their state machines do not run in step.
std::vector<world::CharacterId> spawn_soldier_grid(world::World& w, int n, int tick_every = 0, double dt = 0.0);

}  // namespace guff::bench
