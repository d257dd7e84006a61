// A Frame's head as the stream registry writes it when a frame's write starts (write_frame_head,
// server/stream_registry.h): byte for byte protobuf's encoding of Frame fields 1-4, in two parts
// that each fit a gRPC slice inline.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>

#include "guff/v1/guff.pb.h"
#include "stream_registry.h"

namespace guff::test {
namespace {

TEST(FrameHead, IsProtobufsEncodingOfFieldsOneToFour) {
  struct Case {
    uint64_t tick;
    double server_time;
    int64_t sampled_unix_ns;
    uint64_t drops;
  };
  const Case cases[] = {
      {0, 0.0, 0, 0},
      {1, 0.0, 0, 0},
      {0, 0.0, 0, 1},
      {54, 0.9, 1'765'000'000'123'456'789, 1},
      {127, 2057.25, 128, 16383},
      {std::numeric_limits<uint64_t>::max(), -0.0, -1, std::numeric_limits<uint64_t>::max()},
      {300, std::numeric_limits<double>::infinity(), std::numeric_limits<int64_t>::min(), 16384},
  };
  for (const Case& c : cases) {
    guff::v1::Frame f;
    f.set_tick(c.tick);
    f.set_server_time(c.server_time);
    f.set_sampled_unix_ns(c.sampled_unix_ns);
    f.set_drops(c.drops);
    server::FrameHead head;
    server::write_frame_head(c.tick, c.server_time, c.sampled_unix_ns, c.drops, head);
    EXPECT_LE(head.first_size, sizeof head.first);
    EXPECT_LE(head.second_size, sizeof head.second);
    const std::string got = std::string(reinterpret_cast<const char*>(head.first), head.first_size) +
                            std::string(reinterpret_cast<const char*>(head.second), head.second_size);
    EXPECT_EQ(got, f.SerializeAsString()) << "tick " << c.tick << " drops " << c.drops;
  }
}

}  // namespace
}  // namespace guff::test
