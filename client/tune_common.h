#pragma once
// Shared by the `guff tune` subcommands: loading a mesh + anim, the plan flags, progress on a
// terminal.
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "cli.h"
#include "guff/md5/md5.h"
#include "guff/rig/model.h"
#include "guff/tuning/plan.h"
#include "guff/tuning/shapes.h"

namespace guff::cli::tune {

inline constexpr const char* kTuneGroup = "tune commands";

// guff tune plot (tune_plot.cpp), added to `tune`.
void add_plot(CLI::App& tune, Command& chosen);

// A progress line "tune <what>: 1.2 s, 40 keyframes (33.3/s), 2.1 s left" on stderr, only on a
// terminal and without --json (client/progress.h).
tuning::Progress progress_for(const std::string& what, const std::string& unit, bool json);

// A model and one clip with its keyframe shapes and segment distances.
struct Analysed {
  std::string mesh_path, anim_path;
  Model model;
  md5::AnimFile anim;
  std::shared_ptr<const Clip> clip;
  tuning::KeyframeShapes shapes;
  std::vector<double> distances;
};
// Loads and analyses; on failure prints "guff tune <cmd>: <error>" and returns false. `json`:
// whether the command's output is JSON (no progress line then).
bool load_analysed(const std::string& cmd, const std::string& mesh_path, const std::string& anim_path,
                   const Model* shared_model, bool json, Analysed& out);

// The plan flags as given (every planning command takes them; checked as they are read).
struct PlanArgs {
  std::string evolution;  // "" not given
  bool uniformity = false, no_uniformity = false;
  double timing = 1.0, fps_ref = 60.0;
  double total = -1.0, mean = -1.0, min = 0.0, max = -1.0;  // < 0: not given
  double middle = tuning::PlanRequest{}.middle, exponent = tuning::PlanRequest{}.exponent;
};
void add_plan_flags(CLI::App& cmd, PlanArgs& args);
// The positionals MESH and ANIM of the one-clip commands (analyze, plot), both required.
void add_mesh_and_anim(CLI::App& cmd, std::string& mesh, std::string& anim);
struct PlanFlags {
  tuning::PlanRequest request;
  double timing = 1.0;
  double fps_ref = 60.0;
  double mean = -1.0;  // per-segment mean requested (total = round(mean * segments)), < 0: none
};
// The plan from the flags; `uniformity_default` is whether uniformity is on without --uniformity /
// --no-uniformity. Prints the error and returns false on flags that do not go together.
bool read_plan_flags(const std::string& cmd, const PlanArgs& args, bool uniformity_default,
                     tuning::Curve evolution_default, PlanFlags& out);
// The request for one clip (resolves --mean against its segment count).
tuning::PlanRequest request_for(const PlanFlags& flags, int segments);

}  // namespace guff::cli::tune
