#pragma once
// A server without the network, for the SDK's decoding and interpolation tests: a World of sample
// soldiers ticked in the test and guffd's own Publisher and TypeCatalogue (server/), so the Frames
// are exactly those guffd streams (same fields, same encoders, same frame grid). Deterministic: no
// wall clock anywhere (sampled_unix_ns is a function of the tick).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "guff/v1/guff.pb.h"
#include "guff/world/world.h"
#include "publisher.h"
#include "type_catalogue.h"
#include "world/soldier.h"

namespace guff::test {

class LocalServer {
 public:
  // Soldiers of the sample type; `tick_rate` is the World's ticks per second.
  explicit LocalServer(double tick_rate) : tick_rate_(tick_rate) {
    EXPECT_TRUE(world_.add_type(soldier_type()).ok());
    types_.describe(world_);
  }

  world::CharacterId spawn(Vec3 position, float heading, const char* state) {
    world::SpawnParams p;
    p.position = position;
    p.heading = heading;
    p.state = state;
    auto id = world_.spawn("soldier", p);
    EXPECT_TRUE(id.ok()) << (id.ok() ? "" : id.error().to_string());
    return id.ok() ? *id : world::kNoId;
  }

  // A stream (all characters) at `fps` in `format`; returns its index.
  size_t add_stream(double fps, guff::v1::PoseFormat format) {
    server::StreamDesc d;
    d.settings.fps = fps;
    d.settings.format = format;
    streams_.push_back(d);
    sink_.grow(streams_.size());
    return streams_.size() - 1;
  }

  // One tick and the publisher's fan-out. got(stream) says whether the stream got a frame.
  void tick() {
    world_.tick(1.0 / tick_rate_);
    sink_.clear_flags();
    const int64_t unix_ns = 1'700'000'000'000'000'000 + static_cast<int64_t>(world_.tick_count()) * 1000;
    publisher_.publish(world_, streams_, unix_ns, sink_);
  }
  bool got(size_t stream) const { return sink_.ready[stream] != 0; }
  const guff::v1::Frame& frame(size_t stream) const { return sink_.frames[stream]; }

  world::World& world() { return world_; }
  const guff::v1::ListTypesReply& list_types() const { return types_.list_types(); }
  double tick_rate() const { return tick_rate_; }

 private:
  // Keeps each stream's last frame, parsed from the bytes guffd would send.
  struct Sink final : server::FrameSink {
    std::vector<guff::v1::Frame> frames;
    std::vector<char> ready;
    std::string bytes;
    void grow(size_t n) {
      frames.resize(n);
      ready.assign(n, 0);
    }
    void clear_flags() { std::fill(ready.begin(), ready.end(), 0); }
    void frame_ready(size_t stream, const server::WireFrame& frame) override {
      bytes.clear();
      server::append_bytes(frame, bytes);
      EXPECT_TRUE(frames[stream].ParseFromString(bytes));
      ready[stream] = 1;
    }
    void refuse(size_t stream, const server::Refusal&) override { ADD_FAILURE() << "stream " << stream << " refused"; }
  };

  double tick_rate_;
  world::World world_;
  server::TypeCatalogue types_;
  server::Publisher publisher_{types_, tick_rate_, nullptr};
  std::vector<server::StreamDesc> streams_;
  Sink sink_;
};

}  // namespace guff::test
