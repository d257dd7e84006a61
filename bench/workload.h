#pragma once
// Benchmark workloads: W1 (the standard synthetic character), the sample soldier and Bob.

#include <memory>
#include <string>
#include <vector>

#include "guff/rig/model.h"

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

}  // namespace guff::bench
