// The animation jobs on each workload: sampling (sequential and random access), blending,
// local -> model, skinning, and a whole character frame.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/sample/soldier.h"
#include "workload.h"

namespace guff::bench {
namespace {

struct Buffers {
  std::vector<Transform> a, b, blended, model;
  std::vector<JointMatrix> palette;
  std::vector<Vec3> positions, normals;
  explicit Buffers(const Workload& w) {
    const size_t nj = size_t(w.model.skeleton->num_joints());
    a.resize(nj);
    b.resize(nj);
    blended.resize(nj);
    model.resize(nj);
    palette.resize(nj);
    positions.resize(size_t(w.model.mesh->num_vertices()));
    normals.resize(positions.size());
  }
};

// Keeps a job's output observable, so the optimizer cannot drop the work that wrote it.
template <class T>
void keep(const std::vector<T>& out) {
  benchmark::DoNotOptimize(out.data());
  benchmark::ClobberMemory();
}

// Advances like a 60 Hz tick: 1/60 s of clip time per call, looping.
struct Clock {
  float position = 0.0f, step, last;
  explicit Clock(const Clip& c) : step(static_cast<float>(c.frame_rate()) / 60.0f), last(c.last_position()) {}
  float next() {
    position += step;
    if (position > last) position -= last;
    return position;
  }
};

void sample_sequential(benchmark::State& state, const Workload* w) {
  Buffers buf(*w);
  Clock clock(*w->a);
  for (auto _ : state) {
    SampleJob{w->a.get(), clock.next(), buf.a}.run();
    keep(buf.a);
  }
  state.counters["joints"] = static_cast<double>(w->a->num_joints());
}

void sample_random(benchmark::State& state, const Workload* w) {
  Buffers buf(*w);
  std::vector<float> positions(4096);
  uint32_t x = 12345;
  for (float& p : positions) {
    x = x * 1664525u + 1013904223u;
    p = w->a->last_position() * static_cast<float>(x >> 8) / static_cast<float>(1u << 24);
  }
  size_t i = 0;
  for (auto _ : state) {
    SampleJob{w->a.get(), positions[i++ & 4095], buf.a}.run();
    keep(buf.a);
  }
}

// The blend weight of iteration k: 0, 0.01, ..., 1, then again from 0. Computed from an integer
// (not accumulated: 100 additions of 0.01f reach 1.0099994, which BlendJob refuses, so 1 in 102
// iterations did no work).
float sweep_weight(unsigned k) { return static_cast<float>(k % 101u) / 100.0f; }

// BlendJob::run()'s result: a refused job would make the figure a lie.
void must_run(benchmark::State& state, bool ran) {
  if (!ran) state.SkipWithError("BlendJob refused its input");
}

void blend2(benchmark::State& state, const Workload* w) {
  Buffers buf(*w);
  SampleJob{w->a.get(), 3.3f, buf.a}.run();
  SampleJob{w->b.get(), 7.7f, buf.b}.run();
  unsigned k = 0;
  for (auto _ : state) {
    must_run(state, BlendJob{buf.a, buf.b, sweep_weight(k++), buf.blended}.run());
    keep(buf.blended);
  }
}

void local_to_model(benchmark::State& state, const Workload* w) {
  Buffers buf(*w);
  SampleJob{w->a.get(), 3.3f, buf.a}.run();
  LocalToModelJob job{.skeleton = w->model.skeleton.get(), .local = buf.a, .model = buf.model};
  for (auto _ : state) {
    job.run();
    keep(buf.model);
  }
}

void skin(benchmark::State& state, const Workload* w, bool normals) {
  Buffers buf(*w);
  SampleJob{w->a.get(), 3.3f, buf.a}.run();
  LocalToModelJob l2m{.skeleton = w->model.skeleton.get(), .local = buf.a, .model = buf.model};
  l2m.run();
  SkinJob job;
  job.mesh = w->model.mesh.get();
  job.model = buf.model;
  job.palette = buf.palette;
  job.positions = buf.positions;
  if (normals) job.normals = buf.normals;
  for (auto _ : state) {
    job.run();
    keep(buf.positions);
  }
  state.SetItemsProcessed(state.iterations() * w->model.mesh->num_vertices());
}

void character_frame(benchmark::State& state, const Workload* w) {
  Buffers buf(*w);
  Clock ca(*w->a), cb(*w->b);
  cb.position = 0.37f * w->b->last_position();
  LocalToModelJob l2m{.skeleton = w->model.skeleton.get(), .local = buf.blended, .model = buf.model};
  unsigned k = 0;
  for (auto _ : state) {
    SampleJob{w->a.get(), ca.next(), buf.a}.run();
    SampleJob{w->b.get(), cb.next(), buf.b}.run();
    must_run(state, BlendJob{buf.a, buf.b, sweep_weight(k++), buf.blended}.run());
    l2m.run();
    keep(buf.model);
  }
}

void register_workload(const Workload* w) {
  const std::string p = w->name + "/";
  benchmark::RegisterBenchmark((p + "sample_sequential").c_str(), sample_sequential, w);
  benchmark::RegisterBenchmark((p + "sample_random").c_str(), sample_random, w);
  benchmark::RegisterBenchmark((p + "blend2").c_str(), blend2, w);
  benchmark::RegisterBenchmark((p + "local_to_model").c_str(), local_to_model, w);
  benchmark::RegisterBenchmark((p + "skin_positions").c_str(), skin, w, false);
  benchmark::RegisterBenchmark((p + "skin_positions_normals").c_str(), skin, w, true);
  benchmark::RegisterBenchmark((p + "character_frame").c_str(), character_frame, w);
}

}  // namespace

// Builds every workload once and registers its benchmarks. Called from main.
void register_job_benchmarks(std::vector<Workload>& storage) {
  storage.push_back(make_w1());
  // The built-in soldier: walk, blended with run in character_frame.
  {
    const sample::SampleCharacter soldier = sample::make_soldier();
    auto model = build_model(soldier.mesh, "soldier");
    std::shared_ptr<const Clip> walk, run;
    for (const auto& c : soldier.clips) {
      if (!model) break;
      auto clip = Clip::build(c.anim, *model->skeleton, c.name);
      if (!clip) continue;
      if (c.name == "walk") walk = *clip;
      if (c.name == "run") run = *clip;
    }
    if (model && walk && run) storage.push_back(Workload{"Soldier", std::move(*model), walk, run});
  }
  const std::string bob_dir = std::string(GUFF_SHARED_DIR) + "/data/md5";
  if (std::filesystem::exists(bob_dir + "/Bob.md5mesh")) {
    auto model = load_model(bob_dir + "/Bob.md5mesh");
    if (model) {
      auto clip = load_clip(bob_dir + "/Bob.md5anim", *model->skeleton);
      if (clip) storage.push_back(Workload{"Bob", std::move(*model), *clip, *clip});
    }
  }
  for (const Workload& w : storage) register_workload(&w);
}

}  // namespace guff::bench
