// `guff tune analyze` without the file reading: skin every keyframe, the segment distances
// (paper eq. 1) and the whole segment table (uniformity, three evolution curves, combined).
// Also the transition analysis of the soldier's shipped configuration.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "guff/config/assets.h"
#include "guff/config/sample_character.h"
#include "guff/rig/model.h"
#include "guff/sample/soldier.h"
#include "guff/tuning/plan.h"
#include "guff/tuning/shapes.h"

namespace guff::bench {
namespace {

struct AnalyzeInput {
  Model model;
  std::shared_ptr<const Clip> clip;
};

void analyze(benchmark::State& state, const AnalyzeInput* in) {
  tuning::PoseShaper shaper(*in->model.skeleton, in->model.mesh.get());
  tuning::PlanRequest request;
  request.evolution = tuning::Curve::kCubic;
  for (auto _ : state) {
    const tuning::KeyframeShapes shapes = tuning::shape_keyframes(shaper, *in->clip);
    const auto distances = tuning::segment_distances(shapes);
    const auto table = tuning::analyze_segments(distances, request, 1.0, in->clip->frame_rate(), 60.0);
    benchmark::DoNotOptimize(table.rows.data());
  }
  state.counters["keyframes"] = in->clip->num_frames();
  state.counters["vertices"] = in->model.mesh->num_vertices();
}

struct CheckInput {
  config::v1::Character config;
  config::CharacterAssets assets;
};

void check(benchmark::State& state, const CheckInput* in) {
  for (auto _ : state) {
    config::CheckReport report;
    config::analyze_character(in->config, in->assets, report);
    benchmark::DoNotOptimize(report.warnings.data());
  }
}

}  // namespace

void register_tuning_benchmarks() {
  static std::vector<std::unique_ptr<AnalyzeInput>> inputs;
  static CheckInput soldier_check;
  const std::string bob_dir = std::string(GUFF_SHARED_DIR) + "/data/md5";
  if (std::filesystem::exists(bob_dir + "/Bob.md5mesh")) {
    auto model = load_model(bob_dir + "/Bob.md5mesh");
    if (model) {
      auto clip = load_clip(bob_dir + "/Bob.md5anim", *model->skeleton);
      if (clip) {
        inputs.push_back(std::make_unique<AnalyzeInput>(AnalyzeInput{*model, *clip}));
        benchmark::RegisterBenchmark("Tune/analyze/Bob", analyze, inputs.back().get())->Unit(benchmark::kMillisecond);
      }
    }
  }
  const sample::SampleCharacter soldier = sample::make_soldier();
  auto model = build_model(soldier.mesh, "soldier");
  if (!model) return;
  for (const auto& c : soldier.clips) {
    auto clip = Clip::build(c.anim, *model->skeleton, c.name);
    if (clip && c.name == "walk") {
      inputs.push_back(std::make_unique<AnalyzeInput>(AnalyzeInput{*model, *clip}));
      benchmark::RegisterBenchmark("Tune/analyze/Soldier", analyze, inputs.back().get())->Unit(benchmark::kMillisecond);
    }
  }
  auto cfg = config::make_sample_character(soldier);
  if (!cfg) return;
  soldier_check.config = *cfg;
  soldier_check.assets.model = *model;
  for (const auto& s : cfg->sequences())
    for (const auto& c : soldier.clips)
      if (c.name == s.name()) {
        auto clip = Clip::build(c.anim, *model->skeleton, c.name);
        if (clip) soldier_check.assets.clips.push_back(*clip);
      }
  if (config::resolve_plans(soldier_check.config, soldier_check.assets).empty())
    benchmark::RegisterBenchmark("Tune/check/Soldier", check, &soldier_check)->Unit(benchmark::kMillisecond);
}

}  // namespace guff::bench
