// Wire/*: the pose encoders guffd runs once per watched character, format and tick (server/wire.h),
// on a sampled soldier pose. Bytes per pose are reported as a counter.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/world.h"

namespace guff::bench {
namespace {

struct Pose {
  std::shared_ptr<const world::CharacterType> type;
  std::vector<Transform> local, model;
  std::vector<Vec3> vertices;
};

const Pose& pose() {
  static const Pose p = [] {
    Pose x;
    x.type = *config::sample_character_type(sample::make_soldier());
    const auto& seq = x.type->sequences()[1];
    const size_t n = size_t(x.type->num_joints());
    x.local.resize(n);
    x.model.resize(n);
    SampleJob{&seq.clip(), seq.keyframe_position(7.5), x.local}.run();
    LocalToModelJob{&x.type->skeleton(), x.local, x.model}.run();
    std::vector<JointMatrix> palette(n);
    x.vertices.resize(size_t(x.type->mesh()->num_vertices()));
    SkinJob{x.type->mesh(), x.model, palette, x.vertices, {}}.run();
    return x;
  }();
  return p;
}

template <typename Encode>
void run(benchmark::State& state, Encode encode) {
  std::string out;
  for (auto _ : state) {
    out.clear();
    encode(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = double(out.size());
}

void quantized(benchmark::State& state) {
  const Pose& p = pose();
  const auto bind = p.type->skeleton().bind_local();
  run(state, [&](std::string& out) { net::encode_joints_quantized(p.local, bind, out); });
}
void joints_f32(benchmark::State& state) {
  const Pose& p = pose();
  run(state, [&](std::string& out) { net::encode_joints_f32(p.local, out); });
}
void vertices_q16(benchmark::State& state) {
  const Pose& p = pose();
  run(state, [&](std::string& out) { net::encode_vertices_q16(p.vertices, out); });
}

}  // namespace

void register_wire_benchmarks() {
  benchmark::RegisterBenchmark("Wire/encode/quantized", quantized);
  benchmark::RegisterBenchmark("Wire/encode/joints_f32", joints_f32);
  benchmark::RegisterBenchmark("Wire/encode/vertices_q16", vertices_q16);
}

}  // namespace guff::bench
