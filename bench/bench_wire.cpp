// Wire/*: the pose encoders guffd runs once per watched character, format and tick (server/wire.h),
// on a sampled soldier pose. Bytes per pose are reported as a counter.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/mesh.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/world.h"

namespace guff::bench {
namespace {

struct Pose {
  std::shared_ptr<const world::CharacterType> type;
  std::vector<Transform> local, model;
  std::vector<Transform> previous;  // the pose 1/30 s earlier (a delta's baseline)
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
    x.previous.resize(n);
    SampleJob{&seq.clip(), seq.keyframe_position(7.5 - x.type->fps_ref() / 30.0), x.previous}.run();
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

// POSE_JOINTS_QUANTIZED_DELTA: the shared part (codes, once per character and tick), and what each
// delta stream adds per character (its record against its baseline), and the client's decode.
constexpr float kStep = 40.0f / 32767.5f;
void quantize_codes(benchmark::State& state) {
  const Pose& p = pose();
  const auto bind = p.type->skeleton().bind_local();
  std::vector<net::JointCode> codes(p.local.size());
  for (auto _ : state) {
    net::quantize_joints(p.local, bind, kStep, codes);
    benchmark::DoNotOptimize(codes.data());
  }
}
struct DeltaInputs {
  std::vector<net::JointCode> now, before;
};
const DeltaInputs& delta_inputs() {
  static const DeltaInputs d = [] {
    const Pose& p = pose();
    const auto bind = p.type->skeleton().bind_local();
    DeltaInputs x{std::vector<net::JointCode>(p.local.size()), std::vector<net::JointCode>(p.local.size())};
    net::quantize_joints(p.local, bind, kStep, x.now);
    net::quantize_joints(p.previous, bind, kStep, x.before);
    return x;
  }();
  return d;
}
void delta_record(benchmark::State& state) {
  const DeltaInputs& d = delta_inputs();
  run(state, [&](std::string& out) { net::encode_joints_delta(d.now, d.before, kStep, 2, out); });
}
void delta_key(benchmark::State& state) {
  const DeltaInputs& d = delta_inputs();
  run(state, [&](std::string& out) { net::encode_joints_key(d.now, kStep, out); });
}
void delta_decode(benchmark::State& state) {
  const DeltaInputs& d = delta_inputs();
  std::string rec;
  net::encode_joints_delta(d.now, d.before, kStep, 2, rec);
  std::vector<net::JointCode> out(d.now.size());
  float step = 0.0f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(net::decode_joint_codes(rec, d.before, kStep, out, step));
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = double(rec.size());
}

}  // namespace

void register_wire_benchmarks() {
  benchmark::RegisterBenchmark("Wire/encode/delta_codes", quantize_codes);
  benchmark::RegisterBenchmark("Wire/encode/delta_record", delta_record);
  benchmark::RegisterBenchmark("Wire/encode/delta_key", delta_key);
  benchmark::RegisterBenchmark("Wire/decode/delta_record", delta_decode);
  benchmark::RegisterBenchmark("Wire/encode/quantized", quantized);
  benchmark::RegisterBenchmark("Wire/encode/joints_f32", joints_f32);
  benchmark::RegisterBenchmark("Wire/encode/vertices_q16", vertices_q16);
}

}  // namespace guff::bench
