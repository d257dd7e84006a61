// Publisher/delta/<budget kbit/s>: one publish() (plan, encode, serialize, build) of 8 delta streams
// at 30 fps, each watching 200 of 2,000 sample soldiers and acknowledging every frame, with no
// budget (0) and with budgets that bind; the world's tick is outside the timing. Counters:
// us_per_publish (a due publish: every stream has a frame), ns_per_interest_character (per
// character of the streams' interests, sent or deferred) and records (characters sent per frame).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <vector>

#include "guff/config/character_type.h"
#include "guff/world/world.h"
#include "publisher.h"
#include "type_catalogue.h"
#include "workload.h"

namespace guff::bench {
namespace {

class NullSink final : public server::FrameSink {
 public:
  void frame_ready(size_t, const server::WireFrame& f) override { records += f.characters; }
  void refuse(size_t, const server::Refusal&) override {}
  uint64_t records = 0;
};

void publisher_delta(benchmark::State& state) {
  const auto kbps = static_cast<uint32_t>(state.range(0));
  constexpr int kCharacters = 2000, kStreams = 8, kWatch = 200;
  constexpr double kTickRate = 60.0;
  ThreadPool pool(1);
  world::World w({}, &pool);
  (void)w.add_type(*config::sample_character_type(sample::make_soldier()));
  server::TypeCatalogue types;
  types.describe(w);
  const std::vector<world::CharacterId> ids = spawn_soldier_grid(w, kCharacters, 50, 1.0 / kTickRate);
  std::vector<server::StreamDesc> streams(kStreams);
  for (int k = 0; k < kStreams; ++k) {
    server::StreamSettings& s = streams[size_t(k)].settings;
    s.fps = 30.0;
    s.format = v1::POSE_JOINTS_QUANTIZED_DELTA;
    s.decodes_every_frame = true;
    s.max_kbps = kbps;
    s.interest.kind = server::Interest::Kind::kIds;
    s.interest.ids.assign(ids.begin() + k * kWatch, ids.begin() + (k + 1) * kWatch);
    s.has_view = true;
    s.eye = w.view(s.interest.ids.front()).world.translation;
  }
  server::Publisher publisher(types, kTickRate, &pool);
  NullSink sink;
  const auto step = [&] {  // two ticks: every 30 fps stream is due on the second
    for (int t = 0; t < 2; ++t) {
      w.tick(1.0 / kTickRate);
      const int64_t t0 = std::chrono::steady_clock::now().time_since_epoch().count();
      publisher.publish(w, streams, t0, sink);
      for (auto& s : streams) s.written_tick = s.ack_tick = w.tick_count();
    }
  };
  for (int i = 0; i < 60; ++i) step();  // warm: baselines, budgets settled
  uint64_t frames = 0;
  sink.records = 0;
  for (auto _ : state) {
    w.tick(1.0 / kTickRate);
    publisher.publish(w, streams, 0, sink);  // (not due: the streams' grids are at 30 fps)
    w.tick(1.0 / kTickRate);
    const auto t0 = std::chrono::steady_clock::now();
    publisher.publish(w, streams, 0, sink);
    const auto t1 = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    for (auto& s : streams) s.written_tick = s.ack_tick = w.tick_count();
    frames += kStreams;
  }
  state.counters["us_per_publish"] =
      benchmark::Counter(double(state.iterations()) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["ns_per_interest_character"] =
      benchmark::Counter(double(state.iterations()) * kStreams * kWatch * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["records"] = frames > 0 ? double(sink.records) / double(frames) : 0.0;
}
BENCHMARK(publisher_delta)
    ->Name("Publisher/delta")
    ->Arg(0)
    ->Arg(2000)
    ->Arg(500)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace guff::bench
