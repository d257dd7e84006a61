// World/tick/N on the sample soldier (sampling, blending when transitioning, FSM, local -> model;
// no skinning), 1 and 2 threads, reported as ns per character per tick; plus the components.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "guff/behaviour/collision.h"
#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/world/world.h"
#include "workload.h"

namespace guff::bench {
namespace {

std::shared_ptr<const world::CharacterType> soldier() {
  static const auto t = *config::sample_character_type(sample::make_soldier());
  return t;
}

// A world where characters keep changing state: staggered starts, an enemy walking through,
// periodic shots, so a share of them is always blending.
void world_tick(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  ThreadPool pool(threads);
  world::World w({}, &pool);
  (void)w.add_type(soldier());
  const std::vector<world::CharacterId> ids = spawn_soldier_grid(w, n);
  const auto enemy = w.add_entity(world::EntityKind::kEnemy, Vec3(-500.0f, 0.0f, 40.0f));
  for (int i = 0; i < 30; ++i) w.tick(1.0 / 60.0);
  int tick = 0;
  int blending = 0;
  for (auto _ : state) {
    ++tick;
    w.move_entity(enemy, Vec3(-500.0f + float(tick % 2000) * 6.0f, float(tick % 97) * 50.0f, 40.0f));
    if (tick % 10 == 0) w.damage(ids[size_t(tick * 31) % ids.size()]);
    if (tick % 7 == 0) w.force_state(ids[size_t(tick * 17) % ids.size()], tick % 14 ? "patrol" : "idle");
    w.tick(1.0 / 60.0);
    if (tick % 64 == 0)
      for (size_t i = 0; i < ids.size(); i += 16) blending += !w.view(ids[i]).following.empty();
  }
  state.counters["ns_per_character"] = benchmark::Counter(double(n) * double(state.iterations()),
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["threads"] = threads;
}

// ---- components on one soldier pose --------------------------------------------------------

void component_sample(benchmark::State& state) {
  const auto& s = soldier()->sequences()[1];
  std::vector<Transform> out(77);
  double p = 0.0;
  for (auto _ : state) {
    p += 1.0;
    if (p > double(s.length())) p = 0.0;
    SampleJob{&s.clip(), s.keyframe_position(p), out}.run();
    benchmark::DoNotOptimize(out.data());
  }
}

void component_blend(benchmark::State& state) {
  std::vector<Transform> a(77), b(77), out(77);
  SampleJob{&soldier()->sequences()[0].clip(), 3.5f, a}.run();
  SampleJob{&soldier()->sequences()[1].clip(), 7.25f, b}.run();
  for (auto _ : state) {
    BlendJob{a, b, 0.4f, out}.run();
    benchmark::DoNotOptimize(out.data());
  }
}

void component_local_to_model(benchmark::State& state) {
  std::vector<Transform> local(77), model(77);
  SampleJob{&soldier()->sequences()[0].clip(), 3.5f, local}.run();
  for (auto _ : state) {
    LocalToModelJob{&soldier()->skeleton(), local, model}.run();
    benchmark::DoNotOptimize(model.data());
  }
}

// The FSM's per-tick work: perception (OBB vs two enemy spheres) and the decision.
void component_fsm(benchmark::State& state) {
  const auto& type = *soldier();
  behaviour::FsmState f;
  f.state = 1;
  playback::AnimatorStep step;
  step.active_sequence = 1;
  const Aabb bounds = type.sequences()[1].bounds(3.0);
  double clock = 0.0;
  for (auto _ : state) {
    step.active_from = std::fmod(clock, 60.0);
    step.active_to = step.active_from + 1.0;
    clock += 1.0;
    const auto box = behaviour::make_obb(bounds, Transform{Vec3(float(clock), 0, 0), Quat(1, 0, 0, 0)});
    behaviour::Perception seen;
    seen.clock = clock;
    seen.detected = behaviour::intersects_sphere(box, Vec3(900.0f, 10.0f, 0.0f), 400.0f) ||
                    behaviour::intersects_sphere(box, Vec3(-900.0f, 10.0f, 0.0f), 400.0f);
    const auto d = behaviour::decide(type.fsm(), f, seen, step, type.sequences());
    benchmark::DoNotOptimize(d);
  }
}

// Snapshots of N soldiers: what the tick thread pays for a periodic snapshot (copy_snapshot into a
// reused copy) and what it would pay without the snapshot thread (save_snapshot_bytes: a fresh
// buffer, encoding, checksums); encode is the snapshot thread's share (into a reused buffer).
// bytes_per_second is over the encoded snapshot.
void world_snapshot(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int which = static_cast<int>(state.range(1));  // 0 copy, 1 encode a copy, 2 save_snapshot_bytes
  world::World w;
  (void)w.add_type(soldier());
  for (int i = 0; i < n; ++i) {
    world::SpawnParams p;
    p.position = Vec3(float(i % 100) * 120.0f, float(i / 100) * 120.0f, 0.0f);
    p.state = i % 2 ? "idle" : "patrol";
    (void)w.spawn("soldier", p);
  }
  for (int i = 0; i < 10; ++i) w.tick(1.0 / 60.0);
  // As guffd does it: one copy and one output buffer, reused (so no fresh pages after the first).
  std::shared_ptr<world::World::SnapshotCopy> copy;
  w.copy_snapshot(copy);
  std::vector<uint8_t> out;
  world::World::encode_snapshot(*copy, out);
  const size_t bytes = out.size();
  for (auto _ : state) {
    if (which == 0) w.copy_snapshot(copy);
    else if (which == 1) world::World::encode_snapshot(*copy, out);
    else benchmark::DoNotOptimize(w.save_snapshot_bytes());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * static_cast<int64_t>(state.iterations()));
  state.counters["snapshot_MB"] = double(bytes) / 1e6;
}

}  // namespace

void register_world_benchmarks() {
  for (int n : {1000, 10000})
    for (int which = 0; which < 3; ++which)
      benchmark::RegisterBenchmark(("World/snapshot/" + std::to_string(n) + "/" +
                                    (which == 0   ? "copy"
                                     : which == 1 ? "encode"
                                                  : "save_bytes"))
                                       .c_str(),
                                   world_snapshot)
          ->Args({n, which})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
  for (int n : {1000, 10000})
    for (int t : {1, 2})
      benchmark::RegisterBenchmark(("World/tick/" + std::to_string(n) + "/threads:" + std::to_string(t)).c_str(),
                                   world_tick)
          ->Args({n, t})
          ->Unit(benchmark::kMicrosecond)
          ->UseRealTime();
  benchmark::RegisterBenchmark("World/component/fsm", component_fsm);
  benchmark::RegisterBenchmark("World/component/sample", component_sample);
  benchmark::RegisterBenchmark("World/component/blend", component_blend);
  benchmark::RegisterBenchmark("World/component/local_to_model", component_local_to_model);
}

}  // namespace guff::bench
