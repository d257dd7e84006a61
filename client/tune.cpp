// guff tune: the intermediate configuration stage (paper sections 3 and 4) on the command line.
//   analyze  the segment table of one clip (distances and counts under every control)
//   plan     writes a character configuration (guff.config.v1 JSON)
//   reduce   keyframe reduction: a smaller md5anim plus its segment plan
//   check    validates a configuration and prints the transition warnings (exit 0 / 2 / 1)
//   plot     the paper's figures 9 and 10 as SVG
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "guff/base/json.h"
#include "guff/config/assets.h"
#include "guff/config/planner.h"
#include "guff/tuning/reduce.h"
#include "tune_common.h"

namespace guff::cli {
namespace tune {

namespace {

constexpr const char* kTuneAbout =
    "the intermediate configuration stage (paper sections 3 and 4): segment tables, plans,\n"
    "keyframe reduction, transition checks, the paper's figures 9 and 10";

constexpr const char* kPlanFlagsHelp =
    R"(plan flags (analyze, plan, plot): --evolution none|sine|parabola|cubic (analyze/plot default
  cubic) --timing T (1) --total N | --mean M (default: Doom's total, fps_ref/frameRate - 1 per
  segment) --min N --max N --middle W (evolution weight of the middle relative to the ends,
  default 0.25) --exponent E (uniformity relation exponent, default 1) --fps-ref F (60)
  --uniformity | --no-uniformity)";

// `path` relative to `dir` when both resolve (so a configuration moves with its files).
std::string relative_to(const std::string& path, const std::string& dir) {
  std::error_code ec;
  const auto abs_path = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
  const auto abs_dir = std::filesystem::weakly_canonical(std::filesystem::absolute(dir.empty() ? "." : dir, ec), ec);
  if (ec) return path;
  const auto rel = abs_path.lexically_relative(abs_dir);
  return rel.empty() ? path : rel.string();
}

std::string folder_of(const std::string& path) {
  const std::string p = std::filesystem::path(path).parent_path().string();
  return p.empty() ? "." : p;
}

// ---- analyze ------------------------------------------------------------------------------------

struct AnalyzeFlags {
  std::string mesh, anim;
  PlanArgs plan;
  bool json = false;
};

// The frame-count columns of a segment row, in table order: their JSON keys and their values.
constexpr std::array<const char*, 6> kCountColumns = {"doom", "uniformity", "sine", "parabola", "cubic", "combined"};
std::array<int, kCountColumns.size()> counts_of(const tuning::SegmentRow& r) {
  return {r.doom, r.uniformity, r.sine, r.parabola, r.cubic, r.combined};
}
// Writes one field per count column.
template <class T>
void count_fields(JsonWriter& w, const std::array<T, kCountColumns.size()>& values) {
  for (size_t i = 0; i < values.size(); ++i) w.field(kCountColumns[i], values[i]);
}

int analyze(const AnalyzeFlags& o) {
  PlanFlags flags;
  if (!read_plan_flags("analyze", o.plan, true, tuning::Curve::kCubic, flags)) return 1;
  Analysed a;
  if (!load_analysed("analyze", o.mesh, o.anim, nullptr, o.json, a)) return 1;
  const int segments = a.clip->num_frames() - 1;
  const tuning::PlanRequest request = request_for(flags, segments);
  const tuning::SegmentTable table =
      tuning::analyze_segments(a.distances, request, flags.timing, a.clip->frame_rate(), flags.fps_ref);
  std::array<long long, kCountColumns.size()> sums{};
  double distance_sum = 0.0;
  for (const auto& r : table.rows) {
    const auto counts = counts_of(r);
    for (size_t i = 0; i < counts.size(); ++i) sums[i] += counts[i];
    distance_sum += r.distance;
  }
  const double size = tuning::shape_size(a.shapes);
  if (o.json) {
    std::string out;
    JsonWriter w(out);
    w.begin_object();
    w.field("format", "guff.tune.analyze.v1");
    w.field("mesh", a.mesh_path).field("anim", a.anim_path);
    w.field("keyframes", a.clip->num_frames()).field("frame_rate", a.clip->frame_rate());
    w.field("points", a.shapes.num_points).field("model_size", size);
    w.field("fps_ref", flags.fps_ref).field("uniformity_enabled", request.uniformity);
    w.field("evolution", tuning::curve_name(request.evolution)).field("middle", request.middle);
    w.field("exponent", request.exponent).field("timing", flags.timing);
    w.field("min_frames", request.min_frames);
    w.key("max_frames");
    if (request.max_frames == INT_MAX) w.null();
    else w.value(request.max_frames);
    w.field("total", static_cast<long long>(table.total))
        .field("combined_total", static_cast<long long>(table.combined_total));
    w.key("segments").begin_array();
    for (const auto& r : table.rows) {
      w.begin_object().field("from", r.from).field("to", r.to);
      w.field("distance", r.distance).field("normalized", r.normalized);
      count_fields(w, counts_of(r));
      w.end_object();
    }
    w.end_array();
    w.key("totals").begin_object().field("distance", distance_sum);
    count_fields(w, sums);
    w.end_object();
    w.key("playback_frames")
        .begin_object()
        .field("doom", static_cast<long long>(sums[0] + segments))
        .field("combined", static_cast<long long>(sums[5] + segments))
        .end_object();
    w.end_object();
    out += '\n';
    std::fwrite(out.data(), 1, out.size(), stdout);
    return 0;
  }
  std::printf("%s + %s: %d keyframes at %d fps, %d points, size %.4g\n", a.mesh_path.c_str(), a.anim_path.c_str(),
              a.clip->num_frames(), a.clip->frame_rate(), a.shapes.num_points, size);
  std::printf("total %lld intermediate frames before timing (%s uniformity, evolution %s, middle %.3g, timing %.3g)\n",
              table.total, request.uniformity ? "with" : "without",
              std::string(tuning::curve_name(request.evolution)).c_str(), request.middle, flags.timing);
  std::printf("%9s %12s %6s %5s %5s %5s %5s %5s %8s\n", "segment", "distance", "norm", "doom", "unif", "sine", "parab",
              "cubic", "combined");
  for (const auto& r : table.rows)
    std::printf("%4d-%-4d %12.5g %6.3f %5d %5d %5d %5d %5d %8d\n", r.from, r.to, r.distance, r.normalized, r.doom,
                r.uniformity, r.sine, r.parabola, r.cubic, r.combined);
  std::printf("%9s %12.5g %6s %5lld %5lld %5lld %5lld %5lld %8lld\n", "total", distance_sum, "", sums[0], sums[1],
              sums[2], sums[3], sums[4], sums[5]);
  return 0;
}

// ---- plan ---------------------------------------------------------------------------------------

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i <= s.size()) {
    const size_t c = std::min(s.find(',', i), s.size());
    if (c > i) out.push_back(s.substr(i, c - i));
    i = c + 1;
  }
  return out;
}

struct PlanCommandFlags {
  std::string mesh;
  std::vector<std::string> anims;
  PlanArgs plan;
  std::string output, name, cycles;
  bool cycles_given = false;
};

int plan(const PlanCommandFlags& o) {
  PlanFlags flags;
  if (!read_plan_flags("plan", o.plan, false, tuning::Curve::kNone, flags)) return 1;
  const std::string& output = o.output;
  const std::string out_dir = folder_of(output);
  const std::string& mesh_path = o.mesh;
  auto model = load_model(mesh_path);
  if (!model) return fail("guff tune plan", model.error().to_string());
  std::optional<std::vector<std::string>> cycles;
  if (o.cycles_given) cycles = o.cycles == "none" ? std::vector<std::string>{} : split_list(o.cycles);

  config::v1::Character character;
  character.set_name(!o.name.empty() ? o.name : std::filesystem::path(mesh_path).stem().string());
  character.set_mesh(relative_to(mesh_path, out_dir));
  character.mutable_fsm()->set_fps_ref(flags.fps_ref);
  config::PlanOptions options;
  options.timing = flags.timing;
  options.fps_ref = flags.fps_ref;
  for (const std::string& anim_path : o.anims) {
    Analysed a;
    if (!load_analysed("plan", mesh_path, anim_path, &*model, false, a)) return 1;
    const std::string name = a.clip->name();
    if (config::find_sequence(character, name) >= 0) {
      std::fprintf(stderr, "guff tune plan: two anims are called \"%s\"\n", name.c_str());
      return 1;
    }
    options.request = request_for(flags, a.clip->num_frames() - 1);
    const bool cyc =
        cycles ? std::find(cycles->begin(), cycles->end(), name) != cycles->end() : config::looks_cyclic(a.shapes);
    *character.add_sequences() =
        config::plan_sequence(*a.clip, a.shapes, name, relative_to(a.anim_path, out_dir), cyc,
                              config::has_root_motion(*a.clip, tuning::shape_size(a.shapes)), options);
  }
  if (cycles)
    for (const std::string& n : *cycles)
      if (config::find_sequence(character, n) < 0) {
        std::fprintf(stderr, "guff tune plan: --cycles: no anim called \"%s\"\n", n.c_str());
        return 1;
      }
  const auto errors = config::validate_character(character);
  if (!errors.empty()) return fail("guff tune plan", errors.front().to_string());
  if (!write_file("guff tune plan", output, config::character_to_json(character))) return 1;
  std::printf("%s\n", output.c_str());
  return 0;
}

// ---- reduce -------------------------------------------------------------------------------------

// The md5mesh to measure with: --mesh, else the one mesh in the anim's folder that fits it.
std::string find_mesh_for(const std::string& anim_path, const md5::AnimFile& anim) {
  std::error_code ec;
  std::vector<std::string> fits;
  for (const auto& e : std::filesystem::directory_iterator(folder_of(anim_path), ec)) {
    if (e.path().extension() != ".md5mesh") continue;
    auto mesh = md5::load_mesh(e.path().string());
    if (mesh && md5::check_compatible(*mesh, anim).empty()) fits.push_back(e.path().string());
  }
  return fits.size() == 1 ? fits.front() : std::string();
}

struct ReduceFlags {
  std::string anim, output, mesh;
  double tolerance = -1.0, fps_ref = 60.0;
  bool json = false;
};

int reduce(const ReduceFlags& o) {
  const std::string& anim_path = o.anim;
  const std::string& output = o.output;
  const double fps_ref = o.fps_ref;
  double tolerance = o.tolerance;
  auto anim = md5::load_anim(anim_path);
  if (!anim) return fail("guff tune reduce", anim.error().to_string());
  const std::string mesh_path = !o.mesh.empty() ? o.mesh : find_mesh_for(anim_path, *anim);
  Model model;
  if (!mesh_path.empty()) {
    auto m = load_model(mesh_path);
    if (!m) return fail("guff tune reduce", m.error().to_string());
    model = std::move(*m);
  } else {
    // No mesh: a skeleton from the anim's baseframe, measured on joint origins.
    md5::MeshFile bones;
    std::vector<Transform> models;
    for (size_t j = 0; j < anim->hierarchy.size(); ++j) {
      const md5::AnimJoint& aj = anim->hierarchy[j];
      const Transform local{anim->baseframe[j].position, quat_from_md5(anim->baseframe[j].orientation)};
      const Transform m =
          aj.parent >= 0 && size_t(aj.parent) < models.size() ? compose(models[size_t(aj.parent)], local) : local;
      models.push_back(m);
      bones.joints.push_back({aj.name, aj.parent, m.translation, md5_from_quat(m.rotation)});
    }
    auto m = build_model(bones, anim_path);
    if (!m) return fail("guff tune reduce", m.error().to_string());
    model = std::move(*m);
  }
  auto clip = Clip::build(*anim, *model.skeleton, std::filesystem::path(anim_path).stem().string(), anim_path);
  if (!clip) return fail("guff tune reduce", does_not_fit(clip.error(), mesh_path));
  const Mesh* mesh = mesh_path.empty() ? nullptr : model.mesh.get();
  tuning::PoseShaper shaper(*model.skeleton, mesh);
  const tuning::KeyframeShapes shapes =
      tuning::shape_keyframes(shaper, **clip, progress_for("skinning keyframes", "keyframes", o.json));
  if (tolerance < 0.0) tolerance = tuning::default_tolerance(tuning::shape_size(shapes));
  const auto input = tuning::doom_default_plan((*clip)->num_frames() - 1, (*clip)->frame_rate(), fps_ref);
  const tuning::ReductionResult r = tuning::reduce_keyframes(**clip, shaper, shapes, input, tolerance,
                                                             progress_for("reducing keyframes", "keyframes", o.json));
  const md5::AnimFile reduced = tuning::reduced_anim(*anim, r.kept);
  if (!write_file("guff tune reduce", output, md5::write_anim(reduced))) return 1;
  // The plan: a guff.config.v1.Sequence naming the written file.
  config::v1::Sequence seq;
  const std::filesystem::path out_path(output);
  seq.set_name(out_path.stem().string());
  seq.set_anim(out_path.filename().string());
  for (int n : r.segments) seq.add_segments(n);
  seq.set_cycles(config::looks_cyclic(shapes));
  seq.set_root_motion(config::has_root_motion(**clip, tuning::shape_size(shapes)));
  seq.mutable_plan()->set_method(config::v1::PlanSettings::REDUCED);
  seq.mutable_plan()->set_tolerance(tolerance);
  seq.mutable_plan()->set_max_error(r.max_error);
  long long total = 0;
  for (int n : r.segments) total += n;
  seq.mutable_plan()->set_total(static_cast<int>(total));
  const std::string plan_json = config::sequence_to_json(seq);
  std::string plan_path = (out_path.parent_path() / (out_path.stem().string() + ".plan.json")).string();
  if (!write_file("guff tune reduce", plan_path, plan_json)) return 1;
  const long long before_frames = tuning::playback_length(input), after_frames = tuning::playback_length(r.segments);
  if (o.json) {
    std::string out;
    JsonWriter w(out);
    w.begin_object();
    w.field("format", "guff.tune.reduce.v1");
    w.field("anim", anim_path).field("output", output).field("plan", plan_path);
    w.field("metric", mesh ? "vertices" : "joints").field("mesh", mesh_path);
    w.field("tolerance", tolerance).field("max_error", r.max_error).field("worst_frame", r.worst_frame);
    w.field("frames_before", (*clip)->num_frames()).field("frames_after", static_cast<int>(r.kept.size()));
    w.field("bytes_before", static_cast<long long>(r.bytes_before))
        .field("bytes_after", static_cast<long long>(r.bytes_after));
    w.field("playback_frames_before", before_frames).field("playback_frames_after", after_frames);
    w.key("kept").begin_array();
    for (int k : r.kept) w.value(k);
    w.end_array();
    w.key("segments").begin_array();
    for (int n : r.segments) w.value(n);
    w.end_array();
    w.end_object();
    out += '\n';
    std::fwrite(out.data(), 1, out.size(), stdout);
  } else {
    std::printf("%s: %d -> %zu keyframes (measured on %s%s%s), tolerance %.4g, max error %.4g (frame %d)\n",
                anim_path.c_str(), (*clip)->num_frames(), r.kept.size(), mesh ? "the vertices of " : "joint origins",
                mesh ? mesh_path.c_str() : "", "", tolerance, r.max_error, r.worst_frame);
    std::printf("keyframe memory %lld -> %lld bytes (%.1f%%); playback frames %lld -> %lld\n", r.bytes_before,
                r.bytes_after,
                100.0 * static_cast<double>(r.bytes_after) / static_cast<double>(std::max(r.bytes_before, 1LL)),
                before_frames, after_frames);
    std::printf("wrote %s and %s\n", output.c_str(), plan_path.c_str());
  }
  return 0;
}

// ---- check --------------------------------------------------------------------------------------

struct CheckFlags {
  std::string file;
  bool json = false;
};

int check(const CheckFlags& o) {
  const config::CheckReport report =
      config::check_character(o.file, progress_for("skinning sequences", "sequences", o.json));
  if (o.json) {
    const std::string out = config::check_report_json(report);
    std::fwrite(out.data(), 1, out.size(), stdout);
  } else {
    for (const auto& e : report.errors) std::fprintf(stderr, "%s\n", e.located(report.file).c_str());
    for (const auto& w : report.warnings) std::printf("warning: %s\n  fix: %s\n", w.message.c_str(), w.fix.c_str());
    if (report.errors.empty())
      std::printf("%s: %zu sequences, %d transitions (%d pairs): %zu warning%s\n", report.file.c_str(),
                  report.sequences.size(), report.transitions, report.pairs, report.warnings.size(),
                  report.warnings.size() == 1 ? "" : "s");
  }
  return report.exit_code();
}

constexpr CommandInfo kAnalyze{
    "analyze",
    "the segment table: keyframe pair, distance, normalised distance, intermediate frames under\n"
    "Doom's default, uniformity, uniformity with each evolution curve, and combined (with timing)",
    kTuneGroup};
constexpr CommandInfo kPlan{
    "plan", "writes a character configuration; without --uniformity and --evolution: Doom's default plan", kTuneGroup};
constexpr CommandInfo kReduce{
    "reduce",
    "drops keyframes the neighbours reproduce within X (model units; default 0.0005/1.8 of the\n"
    "model's size), writes OUT.md5anim and OUT.plan.json (its segment plan)",
    kTuneGroup};
constexpr CommandInfo kCheck{"check",
                             "validates and prints the transition warnings; exit 0 clean, 2 warnings, 1 errors",
                             kTuneGroup};

}  // namespace

void add_commands(CLI::App& tune, Command& chosen) {
  {
    auto o = std::make_shared<AnalyzeFlags>();
    CLI::App* cmd = add_command(tune, kAnalyze, chosen, o, analyze);
    add_mesh_and_anim(*cmd, o->mesh, o->anim);
    add_json(*cmd, o->json, "the guff.tune.analyze.v1 document");
    add_plan_flags(*cmd, o->plan);
  }
  {
    auto o = std::make_shared<PlanCommandFlags>();
    CLI::App* cmd = add_command(tune, kPlan, chosen, o, plan);
    when_missing(cmd->add_option("MESH", o->mesh, "the .md5mesh")->required(), "expected MESH and at least one ANIM");
    when_missing(cmd->add_option("ANIM", o->anims, "the .md5anims")->required(), "expected MESH and at least one ANIM");
    add_text(*cmd, "--name", o->name, "the character's name (default: the mesh's file name)", "N");
    add_text(*cmd, "--cycles", o->cycles, "the cyclic sequences (default: guessed from the poses)", "A,B|none")
        ->each([o](const std::string&) { o->cycles_given = true; });
    add_output(*cmd, o->output, "the character configuration to write");
    add_plan_flags(*cmd, o->plan);
  }
  {
    auto o = std::make_shared<ReduceFlags>();
    CLI::App* cmd = add_command(tune, kReduce, chosen, o, reduce);
    when_missing(cmd->add_option("ANIM", o->anim, "the .md5anim")->required(), "expected one ANIM");
    add_text(*cmd, "--mesh", o->mesh, "measure on this mesh's vertices (default: the one mesh beside ANIM that fits)",
             "MESH");
    add_number(*cmd, "tolerance", o->tolerance, {.lo = 0, .hi = 1e9, .lo_open = true}, "the error allowed", "X");
    add_number(*cmd, "fps-ref", o->fps_ref, {.lo = 0, .hi = 1000, .lo_open = true},
               "the reference frame rate (default 60)", "F");
    add_json(*cmd, o->json, "the guff.tune.reduce.v1 document");
    add_output(*cmd, o->output, "the reduced animation to write", "OUT.md5anim");
  }
  {
    auto o = std::make_shared<CheckFlags>();
    CLI::App* cmd = add_command(tune, kCheck, chosen, o, check);
    when_missing(cmd->add_option("CHARACTER.json", o->file, "the character configuration")->required(),
                 "expected one CHARACTER.json");
    add_json(*cmd, o->json, "the guff.tune.check.v1 document");
  }
  add_plot(tune, chosen);
}

}  // namespace tune

void add_tune(CLI::App& app, Command& chosen) {
  CLI::App* tune = add_command(app, "tune", tune::kTuneAbout, "offline commands (no server needed)");
  tune->footer(tune::kPlanFlagsHelp);
  tune::add_commands(*tune, chosen);
}

}  // namespace guff::cli
