#include "tune_common.h"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>

namespace guff::cli::tune {

Argv::Argv(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    storage.push_back(a == "-o" ? "--output" : a);
  }
  for (std::string& s : storage) pointers.push_back(s.data());
}

tuning::Progress progress_for(const std::string& what) {
  if (!isatty(STDERR_FILENO)) return {};
  return [what](int done, int total) {
    std::fprintf(stderr, "\rguff tune: %s %d/%d", what.c_str(), done, total);
    if (done >= total) std::fputs("\n", stderr);
    std::fflush(stderr);
  };
}

bool load_analysed(const std::string& cmd, const std::string& mesh_path, const std::string& anim_path,
                   const Model* shared_model, Analysed& out) {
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
    std::fprintf(stderr, "guff tune %s: %s does not fit %s: %s\n", cmd.c_str(), anim_path.c_str(), mesh_path.c_str(),
                 clip.error().message.c_str());
    return false;
  }
  out.clip = *clip;
  tuning::PoseShaper shaper(*out.model.skeleton, out.model.mesh.get());
  out.shapes = tuning::shape_keyframes(shaper, *out.clip, progress_for("skinning " + stem + " keyframes"));
  out.distances = tuning::segment_distances(out.shapes);
  return true;
}

namespace {

bool parse_number(const std::string& text, double& out) {
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, out);
  return !text.empty() && r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

}  // namespace

bool read_plan_flags(const std::string& cmd, const Args& args, bool uniformity_default,
                     tuning::Curve evolution_default, PlanFlags& out) {
  const auto fail = [&](const std::string& m) {
    std::fprintf(stderr, "guff tune %s: %s\n", cmd.c_str(), m.c_str());
    return false;
  };
  out.request.uniformity = uniformity_default;
  if (args.has("uniformity")) out.request.uniformity = true;
  if (args.has("no-uniformity")) out.request.uniformity = false;
  out.request.evolution = evolution_default;
  if (auto e = args.get("evolution"))
    if (!tuning::parse_curve(*e, out.request.evolution))
      return fail("--evolution: '" + *e + "' is not one of none, sine, parabola, cubic");
  const auto number = [&](const char* flag, double lo, double hi, bool lo_open, double& value) {
    auto v = args.get(flag);
    if (!v) return true;
    double d = 0.0;
    if (!parse_number(*v, d) || (lo_open ? !(d > lo) : !(d >= lo)) || d > hi) {
      fail(std::string("--") + flag + ": '" + *v + "' must be a number " + (lo_open ? "> " : ">= ") +
           std::to_string(lo) + " and <= " + std::to_string(hi));
      return false;
    }
    value = d;
    return true;
  };
  double total = -1.0, min = 0.0, max = -1.0;
  if (!number("timing", 0.0, 100.0, true, out.timing) || !number("fps-ref", 0.0, 1000.0, true, out.fps_ref) ||
      !number("total", 0.0, 1e9, false, total) || !number("mean", 0.0, 100000.0, false, out.mean) ||
      !number("min", 0.0, 100000.0, false, min) || !number("max", 0.0, 100000.0, false, max) ||
      !number("middle", 0.0, 1.0, true, out.request.middle) ||
      !number("exponent", 0.0, 16.0, true, out.request.exponent))
    return false;
  if (args.has("total") && args.has("mean")) return fail("give --total or --mean, not both");
  if (total >= 0.0) out.request.total = static_cast<long long>(std::llround(total));
  out.request.min_frames = static_cast<int>(min);
  if (max >= 0.0) {
    if (max < min) return fail("--max must be >= --min");
    out.request.max_frames = static_cast<int>(max);
  }
  return true;
}

tuning::PlanRequest request_for(const PlanFlags& flags, int segments) {
  tuning::PlanRequest r = flags.request;
  if (flags.mean >= 0.0) r.total = std::llround(flags.mean * static_cast<double>(std::max(segments, 0)));
  return r;
}

}  // namespace guff::cli::tune
