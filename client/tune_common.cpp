#include "tune_common.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "progress.h"

namespace guff::cli::tune {

tuning::Progress progress_for(const std::string& what, const std::string& unit, bool json) {
  if (!progress_wanted(stderr_is_tty(), json)) return {};
  auto line = std::make_shared<Progress>("tune " + what, unit, true);
  return [line](int done, int total) {
    line->set_count_limit(total);
    line->update(done);
    if (done >= total) line->finish();
  };
}

bool load_analysed(const std::string& cmd, const std::string& mesh_path, const std::string& anim_path,
                   const Model* shared_model, bool json, Analysed& out) {
  out.mesh_path = mesh_path;
  out.anim_path = anim_path;
  if (shared_model != nullptr) {
    out.model = *shared_model;
  } else {
    auto model = load_model(mesh_path);
    if (!model) {
      std::fprintf(stderr, "guff tune %s: %s\n", cmd.c_str(), model.error().to_string().c_str());
      return false;
    }
    out.model = std::move(*model);
  }
  auto anim = md5::load_anim(anim_path);
  if (!anim) {
    std::fprintf(stderr, "guff tune %s: %s\n", cmd.c_str(), anim.error().to_string().c_str());
    return false;
  }
  out.anim = std::move(*anim);
  const std::string stem = std::filesystem::path(anim_path).stem().string();
  auto clip = Clip::build(out.anim, *out.model.skeleton, stem, anim_path);
  if (!clip) {
    std::fprintf(stderr, "guff tune %s: %s\n", cmd.c_str(), does_not_fit(clip.error(), mesh_path).c_str());
    return false;
  }
  out.clip = *clip;
  tuning::PoseShaper shaper(*out.model.skeleton, out.model.mesh.get());
  out.shapes = tuning::shape_keyframes(shaper, *out.clip, progress_for("skinning " + stem, "keyframes", json));
  out.distances = tuning::segment_distances(out.shapes);
  return true;
}

void add_mesh_and_anim(CLI::App& cmd, std::string& mesh, std::string& anim) {
  when_missing(cmd.add_option("MESH", mesh, "the .md5mesh")->required(), "expected MESH and ANIM");
  when_missing(cmd.add_option("ANIM", anim, "the .md5anim")->required(), "expected MESH and ANIM");
}

void add_plan_flags(CLI::App& cmd, PlanArgs& a) {
  const std::string g = "Plan flags";
  add_text(cmd, "--evolution", a.evolution, "none|sine|parabola|cubic (analyze/plot default cubic)", "CURVE",
           [](const std::string& e) {
             tuning::Curve c{};
             return tuning::parse_curve(e, c) ? std::string()
                                              : "--evolution: '" + e + "' is not one of none, sine, parabola, cubic";
           })
      ->group(g);
  cmd.add_flag("--uniformity", a.uniformity, "uniformity on (plan's default is Doom's plan)")->group(g);
  cmd.add_flag("--no-uniformity", a.no_uniformity, "uniformity off")->group(g);
  add_number(cmd, "timing", a.timing, {.lo = 0, .hi = 100, .lo_open = true}, "playback time factor (default 1)", "T")
      ->group(g);
  add_number(cmd, "total", a.total, {.lo = 0, .hi = 1e9}, "intermediate frames in all (default: Doom's total)")
      ->group(g);
  add_number(cmd, "mean", a.mean, {.lo = 0, .hi = 100000}, "intermediate frames per segment on average", "M")->group(g);
  add_number(cmd, "min", a.min, {.lo = 0, .hi = 100000}, "fewest intermediate frames of a segment")->group(g);
  add_number(cmd, "max", a.max, {.lo = 0, .hi = 100000}, "most intermediate frames of a segment")->group(g);
  add_number(cmd, "middle", a.middle, {.lo = 0, .hi = 1, .lo_open = true},
             "evolution weight of the middle relative to the ends (default 0.25)", "W")
      ->group(g);
  add_number(cmd, "exponent", a.exponent, {.lo = 0, .hi = 16, .lo_open = true},
             "uniformity relation exponent (default 1)", "E")
      ->group(g);
  add_number(cmd, "fps-ref", a.fps_ref, {.lo = 0, .hi = 1000, .lo_open = true}, "the reference frame rate (default 60)",
             "F")
      ->group(g);
}

bool read_plan_flags(const std::string& cmd, const PlanArgs& a, bool uniformity_default,
                     tuning::Curve evolution_default, PlanFlags& out) {
  const auto fail = [&](const std::string& m) {
    std::fprintf(stderr, "guff tune %s: %s\n", cmd.c_str(), m.c_str());
    return false;
  };
  out.request.uniformity = uniformity_default;
  if (a.uniformity && a.no_uniformity) return fail("give --uniformity or --no-uniformity, not both");
  if (a.uniformity) out.request.uniformity = true;
  if (a.no_uniformity) out.request.uniformity = false;
  out.request.evolution = evolution_default;
  if (!a.evolution.empty()) tuning::parse_curve(a.evolution, out.request.evolution);  // checked when read
  out.timing = a.timing;
  out.fps_ref = a.fps_ref;
  out.mean = a.mean;
  out.request.middle = a.middle;
  out.request.exponent = a.exponent;
  if (a.total >= 0.0 && a.mean >= 0.0) return fail("give --total or --mean, not both");
  if (a.total >= 0.0) out.request.total = static_cast<long long>(std::llround(a.total));
  out.request.min_frames = static_cast<int>(a.min);
  if (a.max >= 0.0) {
    if (a.max < a.min) return fail("--max must be >= --min");
    out.request.max_frames = static_cast<int>(a.max);
  }
  return true;
}

tuning::PlanRequest request_for(const PlanFlags& flags, int segments) {
  tuning::PlanRequest r = flags.request;
  if (flags.mean >= 0.0) r.total = std::llround(flags.mean * static_cast<double>(std::max(segments, 0)));
  return r;
}

}  // namespace guff::cli::tune
