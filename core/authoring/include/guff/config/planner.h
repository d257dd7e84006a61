#pragma once
// Turning tuning results into configuration messages: what `guff tune plan` writes and what the
// built-in soldier ships with.

#include <string>

#include "guff/config/v1/character.pb.h"
#include "guff/tuning/plan.h"
#include "guff/tuning/shapes.h"

namespace guff {
class Clip;
}

namespace guff::config {

struct PlanOptions {
  tuning::PlanRequest request;  // uniformity / evolution / total / bounds
  double timing = 1.0;          // written to Sequence.timing (applied at playback)
  double fps_ref = 60.0;        // for Doom's default total
};

// A sequence whose segments come from the plan code over the clip's keyframe shapes.
// `anim` is written as given (make it relative to the configuration's folder).
v1::Sequence plan_sequence(const Clip& clip, const tuning::KeyframeShapes& shapes, const std::string& name,
                           const std::string& anim, bool cycles, bool root_motion, const PlanOptions& options);

// Heuristics for a plan written without a designer's word: a clip cycles when its last keyframe's
// centred shape is within 1% of the model's size of its first; it has root motion when its root
// moves more than 1% of the size over one pass.
bool looks_cyclic(const tuning::KeyframeShapes& shapes);
bool has_root_motion(const Clip& clip, double model_size);

}  // namespace guff::config
