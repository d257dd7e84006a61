#pragma once
// What the publisher's tests share: a World of sample soldiers with a Publisher over it, a sink
// that records the frames, and allocation counters on the pool's threads.
#include <gtest/gtest.h>

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "guff/base/thread_pool.h"
#include "publisher.h"
#include "support/alloc_counter.h"
#include "type_catalogue.h"
#include "world/soldier.h"

namespace guff::test::publisher_fixture {

using server::StreamDesc;
using v1::PoseFormat;

constexpr double kTickRate = 60.0;

// Records every frame: which publish() (by tick) each stream got one in, and keeps the last
// one's bytes (parsed when asked for: the sink itself must not allocate once warm).
class RecordingSink final : public server::FrameSink {
 public:
  explicit RecordingSink(size_t streams) : bytes_(streams), frames_(streams), ticks_(streams), refusals_(streams) {
    for (auto& t : ticks_) t.reserve(1024);
  }
  void frame_ready(size_t stream, const server::WireFrame& frame) override {
    ticks_[stream].push_back(frame.tick);  // reserved: no allocation while warm
    bytes_[stream].clear();                // keeps its capacity
    server::append_bytes(frame, bytes_[stream]);
    EXPECT_EQ(bytes_[stream].size(), frame.size);
  }
  void refuse(size_t stream, const server::Refusal& why) override { refusals_[stream].push_back(why); }
  const std::vector<uint64_t>& ticks(size_t stream) const { return ticks_[stream]; }
  const std::string& bytes(size_t stream) const { return bytes_[stream]; }
  const std::vector<server::Refusal>& refusals(size_t stream) const { return refusals_[stream]; }
  const v1::Frame& last(size_t stream) const {
    EXPECT_TRUE(frames_[stream].ParseFromString(bytes_[stream])) << "stream " << stream;
    return frames_[stream];
  }

 private:
  std::vector<std::string> bytes_;
  mutable std::vector<v1::Frame> frames_;
  std::vector<std::vector<uint64_t>> ticks_;
  std::vector<std::vector<server::Refusal>> refusals_;
};

inline StreamDesc stream(double fps, PoseFormat format = v1::POSE_NONE) {
  StreamDesc d;
  d.settings.fps = fps;
  d.settings.format = format;
  return d;
}

inline std::vector<uint32_t> ids_of(const v1::Frame& f) {
  std::vector<uint32_t> out;
  for (const auto& c : f.characters()) out.push_back(c.id());
  return out;
}

// A world of `n` soldiers on a line along +X (100 apart), standing or patrolling.
struct Bench {
  explicit Bench(int n, int threads = 1, const char* state = "idle",
                 server::PublisherLimits limits = server::PublisherLimits::defaults())
      : pool(threads), world({}, &pool), publisher(types, kTickRate, &pool, limits) {
    EXPECT_TRUE(world.add_type(soldier_type()).ok());
    types.describe(world);
    for (int i = 0; i < n; ++i) {
      world::SpawnParams p;
      p.position = Vec3(100.0f * static_cast<float>(i), 0.0f, 0.0f);
      p.state = state;
      auto id = world.spawn("soldier", p);
      EXPECT_TRUE(id.ok());
      if (id.ok()) ids.push_back(*id);
    }
  }
  server::PublishStats step(std::vector<StreamDesc>& streams, RecordingSink& sink) {
    world.tick(1.0 / kTickRate);
    return publisher.publish(world, streams, 1234567, sink);
  }

  ThreadPool pool;
  world::World world;
  server::TypeCatalogue types;
  server::Publisher publisher;
  std::vector<world::CharacterId> ids;
};

struct PoolCounters {
  explicit PoolCounters(ThreadPool& p) : pool(p), counters(static_cast<size_t>(p.size())) {}
  void start() {
    pool.run_each([](int t, void* c) { static_cast<PoolCounters*>(c)->counters[size_t(t)].emplace(); }, this);
  }
  size_t stop() {
    pool.run_each(
        [](int t, void* c) {
          auto* self = static_cast<PoolCounters*>(c);
          self->total.fetch_add(self->counters[size_t(t)]->count());
          self->counters[size_t(t)].reset();
        },
        this);
    return total.exchange(0);
  }
  ThreadPool& pool;
  std::vector<std::optional<AllocationCounter>> counters;
  std::atomic<size_t> total{0};
};

// The allocations of `ticks` warm publishes (each after its own world tick, which is not
// counted), `acknowledge` called before each as a client's reports would.
template <class Acknowledge>
size_t count_warm_allocations(Bench& b, std::vector<StreamDesc>& streams, RecordingSink& sink, PoolCounters& counters,
                              int ticks, Acknowledge acknowledge) {
  size_t allocations = 0;
  for (int t = 0; t < ticks; ++t) {
    acknowledge();
    b.world.tick(1.0 / kTickRate);
    counters.start();
    b.publisher.publish(b.world, streams, 1, sink);
    allocations += counters.stop();
  }
  return allocations;
}

}  // namespace guff::test::publisher_fixture
