#include "guff/config/planner.h"

#include "guff/rig/clip.h"

namespace guff::config {

namespace {

v1::PlanSettings::Curve to_proto(tuning::Curve c) {
  switch (c) {
    case tuning::Curve::kNone: return v1::PlanSettings::CURVE_NONE;
    case tuning::Curve::kSine: return v1::PlanSettings::SINE;
    case tuning::Curve::kParabola: return v1::PlanSettings::PARABOLA;
    case tuning::Curve::kCubic: return v1::PlanSettings::CUBIC;
  }
  return v1::PlanSettings::CURVE_NONE;
}

}  // namespace

v1::Sequence plan_sequence(const Clip& clip, const tuning::KeyframeShapes& shapes, const std::string& name,
                           const std::string& anim, bool cycles, bool root_motion, const PlanOptions& options) {
  v1::Sequence s;
  s.set_name(name);
  s.set_anim(anim);
  s.set_cycles(cycles);
  s.set_root_motion(root_motion);
  s.set_timing(options.timing);
  const tuning::PlanRequest& r = options.request;
  const bool doom = !r.uniformity && r.evolution == tuning::Curve::kNone;
  const auto distances = tuning::segment_distances(shapes);
  const std::vector<int> plan =
      doom ? tuning::doom_default_plan(clip.num_frames() - 1, clip.frame_rate(), options.fps_ref)
           : tuning::make_plan(distances, r, clip.frame_rate(), options.fps_ref);
  for (int n : plan) s.add_segments(n);
  v1::PlanSettings* p = s.mutable_plan();
  p->set_method(doom           ? v1::PlanSettings::DOOM_DEFAULT
                : r.uniformity ? v1::PlanSettings::UNIFORMITY
                               : v1::PlanSettings::EVOLUTION);
  p->set_evolution(to_proto(r.evolution));
  if (r.evolution != tuning::Curve::kNone) p->set_evolution_middle(r.middle);
  if (r.uniformity) p->set_exponent(r.exponent);
  long long total = 0;
  for (int n : plan) total += n;
  p->set_total(static_cast<int>(total));
  p->set_min_frames(r.min_frames);
  if (r.max_frames != INT_MAX) p->set_max_frames(r.max_frames);
  return s;
}

bool looks_cyclic(const tuning::KeyframeShapes& shapes) {
  if (shapes.num_frames < 2) return false;
  const int last = shapes.num_frames - 1;
  const double d = tuning::centred_shape_distance(shapes.frame(0), shapes.centroids[0], shapes.frame(last),
                                                  shapes.centroids[size_t(last)]);
  return d <= 0.01 * tuning::shape_size(shapes);
}

bool has_root_motion(const Clip& clip, double model_size) {
  return static_cast<double>(glm::length(clip.total_delta())) > 0.01 * model_size;
}

}  // namespace guff::config
