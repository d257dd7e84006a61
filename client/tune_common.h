#pragma once
// Shared by the `guff tune` subcommands: argument preprocessing, loading a mesh + anim, the plan
// flags, progress on a terminal.
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "args.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"
#include "guff/tuning/plan.h"
#include "guff/tuning/shapes.h"

namespace guff::cli::tune {

// argv with "-o X" rewritten as "--output X" (Args only knows --flags).
struct Argv {
  std::vector<std::string> storage;
  std::vector<char*> pointers;
  Argv(int argc, char** argv);
  int argc() const { return static_cast<int>(pointers.size()); }
  char** argv() { return pointers.data(); }
};

// Prints "\rguff tune: <what> done/total" on stderr, only when stderr is a terminal.
tuning::Progress progress_for(const std::string& what);

// A model and one clip with its keyframe shapes and segment distances.
struct Analysed {
  std::string mesh_path, anim_path;
  Model model;
  md5::AnimFile anim;
  std::shared_ptr<const Clip> clip;
  tuning::KeyframeShapes shapes;
  std::vector<double> distances;
};
// Loads and analyses; on failure prints "guff tune <cmd>: <error>" and returns false.
bool load_analysed(const std::string& cmd, const std::string& mesh_path, const std::string& anim_path,
                   const Model* shared_model, Analysed& out);

// The flags every planning command takes.
inline const std::set<std::string> kPlanValueFlags = {"evolution", "timing", "total", "mean", "min", "max",
                                                      "middle", "exponent", "fps-ref"};
struct PlanFlags {
  tuning::PlanRequest request;
  double timing = 1.0;
  double fps_ref = 60.0;
  double mean = -1.0;  // per-segment mean requested (total = round(mean * segments)), < 0: none
};
// Reads the plan flags; `uniformity_default` is whether uniformity is on without --uniformity /
// --no-uniformity. Prints the error and returns false on a bad value.
bool read_plan_flags(const std::string& cmd, const Args& args, bool uniformity_default, tuning::Curve evolution_default,
                     PlanFlags& out);
// The request for one clip (resolves --mean against its segment count).
tuning::PlanRequest request_for(const PlanFlags& flags, int segments);

}  // namespace guff::cli::tune
