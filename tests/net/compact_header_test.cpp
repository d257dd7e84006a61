// Compact headers against the real guffd (ClientReport.compact_header; docs/wire-format.md
// "Compact header"): the demo's walking soldiers streamed twice at the same rate, once with compact
// headers and once with the full fields, in POSE_STATE and POSE_JOINTS_QUANTIZED_DELTA. After the
// SDK's resolver the compact frames are the full ones field for field, bit for bit, at every tick
// both streams sent; and they are smaller by the header's size: POSE_STATE within the 24 bytes per
// character-frame the wire specification states (50 walking soldiers at 30 fps, as in the README). Loss, reordering and
// a lost history are in tests/client/compact_header_test.cpp.
#include <bit>
#include <cstdio>
#include <map>

#include "guff/client/subscription.h"
#include "guff/wire/header_codec.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

client::Connection connect_to(const Guffd& server) {
  client::ConnectOptions o;
  o.address = server.address();
  auto c = client::Connection::open(o);
  EXPECT_TRUE(c.ok());
  return std::move(*c);
}

struct Collected {
  std::map<uint64_t, guff::v1::Frame> frames;
  size_t characters = 0;  // after the first 30 frames (the keys' frames)
  size_t bytes = 0;       // their frames' wire bytes
};

Collected collect(client::Subscription& sub, size_t n) {
  Collected out;
  guff::v1::Frame f;
  client::FrameMeta meta;
  for (size_t k = 0; k < n; ++k) {
    EXPECT_TRUE(sub.wait_for(f, std::chrono::seconds(30), &meta)) << "frame " << k;
    if (k >= 30) {
      out.characters += static_cast<size_t>(f.characters_size());
      out.bytes += meta.wire_bytes;
    }
    out.frames[f.tick()] = f;
  }
  return out;
}

void expect_same_headers(const guff::v1::CharacterFrame& compact, const guff::v1::CharacterFrame& full, uint64_t tick) {
  EXPECT_TRUE(compact.header().empty()) << "resolved before it was handed over";
  const net::CharacterHeader a = net::header_of(compact), b = net::header_of(full);
  for (int i = 0; i < net::kHeaderWide; ++i) EXPECT_EQ(a.wide[i], b.wide[i]) << "tick " << tick << " field " << i;
  for (int i = 0; i < net::kHeaderNarrow; ++i) EXPECT_EQ(a.narrow[i], b.narrow[i]) << "tick " << tick << " f32 " << i;
  for (int i = 0; i < net::kHeaderIndices; ++i) EXPECT_EQ(a.index[i], b.index[i]) << "tick " << tick << " index " << i;
}

void run(guff::v1::PoseFormat format, double* compact_per_character, double* full_per_character) {
  Guffd server({"--demo", "--demo-soldiers", "50"});  // the README's figures: 50 characters at 30 fps
  ASSERT_GT(server.port(), 0);
  const client::Connection conn = connect_to(server);
  client::SubscribeOptions o;
  o.fps = 30.0;
  o.format = format;
  o.queue_frames = 512;  // nothing dropped locally
  auto compact = client::Subscription::start(conn, o);
  o.compact_header = false;
  auto full = client::Subscription::start(conn, o);
  ASSERT_TRUE(compact.ok() && full.ok());
  constexpr size_t kFrames = 150;
  const Collected c = collect(**compact, kFrames);
  const Collected f = collect(**full, kFrames);
  (*compact)->stop();
  (*full)->stop();
  size_t compared = 0, ticks = 0;
  for (const auto& [tick, cf] : c.frames) {
    const auto it = f.frames.find(tick);
    if (it == f.frames.end()) continue;
    ++ticks;
    ASSERT_EQ(cf.characters_size(), it->second.characters_size()) << "tick " << tick;
    for (int i = 0; i < cf.characters_size(); ++i) {
      const auto& a = cf.characters(i);
      const auto& b = it->second.characters(i);
      ASSERT_EQ(a.id(), b.id());
      expect_same_headers(a, b, tick);
      // Delta poses resolve to keys of the same codes, whatever the baselines were.
      if (format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA) {
        EXPECT_EQ(a.pose(), b.pose()) << "tick " << tick;
      }
      ++compared;
    }
  }
  EXPECT_GE(ticks, kFrames / 2) << "the two streams share most ticks";
  EXPECT_GE(compared, 50u * ticks) << "the demo's soldiers are in every frame";
  *compact_per_character = static_cast<double>(c.bytes) / static_cast<double>(c.characters);
  *full_per_character = static_cast<double>(f.bytes) / static_cast<double>(f.characters);
  std::printf(
      "[ compact  ] format %d: %zu characters compared over %zu ticks; %.1f bytes per character-frame "
      "compact, %.1f full\n",
      static_cast<int>(format), compared, ticks, *compact_per_character, *full_per_character);
}

TEST(CompactHeader, StateFramesAreTheFullFramesBitForBitInAtMost24BytesPerCharacter) {
  double compact = 0.0, full = 0.0;
  run(guff::v1::POSE_STATE, &compact, &full);
  EXPECT_LE(compact, 24.0) << "docs/wire-format.md: POSE_STATE with compact headers, <= 24 bytes per character-frame";
  EXPECT_LT(compact + 25.0, full) << "the header fields cost about 45 bytes in full";
}

TEST(CompactHeader, DeltaFramesAreTheFullFramesBitForBitAndSmaller) {
  double compact = 0.0, full = 0.0;
  run(guff::v1::POSE_JOINTS_QUANTIZED_DELTA, &compact, &full);
  EXPECT_LT(compact + 25.0, full);
}

}  // namespace
}  // namespace guff::test
