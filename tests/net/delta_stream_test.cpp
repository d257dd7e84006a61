// POSE_JOINTS_QUANTIZED_DELTA against the real guffd (docs/network.md "Acknowledgements",
// docs/wire-format.md "POSE_JOINTS_QUANTIZED_DELTA"): a stream that acknowledges its frames gets
// deltas after the first, which resolve to poses within the documented bounds of the same ticks'
// POSE_LOCAL_F32 poses; one that never acknowledges gets keys only; a missing-baseline report brings
// keys back; and the SDK's Subscription resolves and acknowledges by itself.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "guff/client/delta.h"
#include "guff/client/pose.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

using Stream = grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>;

void spawn_some(guff::v1::Guff::Stub& stub) {
  for (const char* state : {"patrol", "attack", "flee", "alert", "death"}) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.set_state(state);
    guff::v1::SpawnReply reply;
    ASSERT_TRUE(stub.Spawn(context().get(), req, &reply).ok()) << state;
  }
}

client::TypeTable types_of(guff::v1::Guff::Stub& stub) {
  guff::v1::ListTypesReply list;
  EXPECT_TRUE(stub.ListTypes(context().get(), guff::v1::ListTypesRequest(), &list).ok());
  auto table = client::TypeTable::build(list);
  EXPECT_TRUE(table.ok());
  return std::move(*table);
}

struct Counts {
  size_t keys = 0, deltas = 0;
};
Counts kinds(const guff::v1::Frame& f) {
  Counts c;
  for (const auto& ch : f.characters()) {
    EXPECT_EQ(ch.format(), guff::v1::POSE_JOINTS_QUANTIZED_DELTA);
    net::JointsRecordHeader h;
    EXPECT_TRUE(net::read_joints_record_header(ch.pose(), h));
    (h.delta ? c.deltas : c.keys) += 1;
  }
  return c;
}

guff::v1::ClientReport ack(uint64_t tick, bool missing = false) {
  guff::v1::ClientReport r;
  r.set_ack_tick(tick);
  r.set_missing_baseline(missing);
  return r;
}

TEST(DeltaStream, AcknowledgedFramesBecomeBaselinesAndPosesStayWithinTheBounds) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  spawn_some(*stub);
  const client::TypeTable types = types_of(*stub);
  const client::TypeInfo* soldier = types.find("soldier");
  ASSERT_NE(soldier, nullptr);

  // Three streams at 30 fps, on the same grid: POSE_LOCAL_F32 (the reference), delta with an
  // acknowledgement after every frame, delta never acknowledged.
  std::unique_ptr<grpc::ClientContext> ctx[3];
  std::unique_ptr<Stream> s[3];
  const guff::v1::PoseFormat formats[3] = {guff::v1::POSE_LOCAL_F32, guff::v1::POSE_JOINTS_QUANTIZED_DELTA,
                                           guff::v1::POSE_JOINTS_QUANTIZED_DELTA};
  for (int i = 0; i < 3; ++i) {
    ctx[i] = context(120);
    s[i] = stub->Stream(ctx[i].get());
    ASSERT_TRUE(s[i]->Write(report(30.0, formats[i])));
  }
  std::map<uint64_t, guff::v1::Frame> local, resolved;
  client::DeltaResolver resolver;
  Counts acked_counts, silent_counts;
  size_t record_bytes = 0, records = 0, frames_after_warmup = 0;
  uint64_t missing_sent_at = 0;  // the frame index the missing-baseline report followed
  size_t keys_after_missing = 0, frames_after_missing = 0;
  constexpr int kFrames = 90;
  for (int k = 0; k < kFrames; ++k) {
    guff::v1::Frame f[3];
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(s[i]->Read(&f[i])) << "stream " << i << " frame " << k;
    local[f[0].tick()] = f[0];
    const Counts c = kinds(f[1]);
    if (k == 0) {
      EXPECT_EQ(c.deltas, 0u) << "the first frame has no acknowledged baseline";
    }
    if (k >= 5 && missing_sent_at == 0) {
      for (const auto& ch : f[1].characters()) record_bytes += ch.ByteSizeLong();
      records += static_cast<size_t>(f[1].characters_size());
      ++frames_after_warmup;
    }
    if (missing_sent_at != 0 && static_cast<uint64_t>(k) > missing_sent_at && frames_after_missing < 2) {
      keys_after_missing += c.keys;
      ++frames_after_missing;
    }
    acked_counts.keys += c.keys;
    acked_counts.deltas += c.deltas;
    const Counts q = kinds(f[2]);
    silent_counts.keys += q.keys;
    silent_counts.deltas += q.deltas;
    const client::DeltaResolution r = resolver.resolve(f[1]);
    EXPECT_EQ(r.unresolved, 0u) << "frame " << k;
    EXPECT_EQ(r.malformed, 0u);
    resolved[f[1].tick()] = f[1];
    // At frame 60 the client says it lacks a baseline: the next frames are keys.
    const bool say_missing = k == 60;
    if (say_missing) missing_sent_at = static_cast<uint64_t>(k);
    ASSERT_TRUE(s[1]->Write(ack(f[1].tick(), say_missing)));
  }
  for (int i = 0; i < 3; ++i) {
    ctx[i]->TryCancel();
    s[i]->Finish();
  }
  EXPECT_EQ(silent_counts.deltas, 0u) << "a stream that never acknowledges gets keys only";
  EXPECT_GT(acked_counts.deltas, acked_counts.keys * 5) << "acknowledged streams are mostly deltas";
  // The report reaches the server within a frame or two: by the second frame after it every
  // record is a key (the first may have been built before the report arrived).
  EXPECT_GT(keys_after_missing, 0u);

  // Poses: the resolved records against the POSE_LOCAL_F32 frames of the same ticks.
  const size_t nj = soldier->num_joints();
  std::vector<Transform> reference(nj), got(nj);
  size_t compared = 0;
  float worst_angle = 0.0f;
  double worst_t = 0.0;
  float step = 0.0f;
  for (const auto& [tick, rf] : resolved) {
    const auto lf = local.find(tick);
    if (lf == local.end()) continue;
    for (const auto& rc : rf.characters()) {
      const guff::v1::CharacterFrame* lc = nullptr;
      for (const auto& c : lf->second.characters())
        if (c.id() == rc.id()) lc = &c;
      ASSERT_NE(lc, nullptr);
      ASSERT_EQ(rc.clock(), lc->clock());
      net::JointsRecordHeader h;
      ASSERT_TRUE(net::read_joints_record_header(rc.pose(), h));
      ASSERT_FALSE(h.delta) << "resolved records are keys";
      step = h.step;
      ASSERT_EQ(client::decode_local(*soldier, rc, got), client::DecodeStatus::kOk);
      ASSERT_TRUE(net::decode_joints_f32(lc->pose(), reference));
      for (size_t j = 0; j < nj; ++j) {
        const float angle = rotation_angle_between(got[j].rotation, reference[j].rotation);
        worst_angle = std::max(worst_angle, angle);
        ASSERT_LE(angle, net::kMaxRotationError) << "tick " << tick << " id " << rc.id() << " joint " << j;
        for (int c = 0; c < 3; ++c) {
          const double e = std::fabs(double(got[j].translation[c]) - double(reference[j].translation[c]));
          const double bound = std::max(net::joints_delta_translation_bound(h.step, reference[j].translation[c]),
                                        double(net::kStaticTolerance));
          worst_t = std::max(worst_t, e);
          ASSERT_LE(e, bound) << "tick " << tick << " id " << rc.id() << " joint " << j << " component " << c;
        }
      }
      ++compared;
    }
  }
  const double per_record = records ? double(record_bytes) / double(records) : 0.0;
  std::printf(
      "[ delta    ] guffd: %zu keys, %zu deltas; %zu character-frames within the bounds (rotation max %.5f rad, "
      "translation max %.2g, step %.3g); %.1f bytes per CharacterFrame with its header fields over %zu frames\n",
      acked_counts.keys, acked_counts.deltas, compared, double(worst_angle), worst_t, double(step), per_record,
      frames_after_warmup);
  EXPECT_GE(compared, 80u * 5u);
  // The target: at most 120 bytes per character-frame, header fields included.
  EXPECT_LE(per_record, 120.0);
}

TEST(DeltaStream, ASubscriptionResolvesAndAcknowledgesByItself) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  spawn_some(*stub);
  const client::TypeTable types = types_of(*stub);
  client::ConnectOptions co;
  co.address = server.address();
  auto conn = client::Connection::open(co);
  ASSERT_TRUE(conn.ok());
  client::SubscribeOptions o;
  o.fps = 30.0;
  o.format = guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
  o.queue_frames = 256;
  auto sub = client::Subscription::start(*conn, o);
  ASSERT_TRUE(sub.ok()) << sub.error().to_string();
  client::PoseDecoder decoder;
  size_t frames = 0, poses = 0, wire = 0;
  guff::v1::Frame f;
  client::FrameMeta meta;
  while (frames < 60) {
    ASSERT_TRUE((*sub)->wait_for(f, std::chrono::seconds(30), &meta)) << "frame " << frames;
    ++frames;
    if (frames > 5) wire += meta.wire_bytes;
    for (const auto& c : f.characters()) {
      ASSERT_EQ(decoder.decode(types, c), client::DecodeStatus::kOk) << "frame " << frames << " id " << c.id();
      ++poses;
    }
  }
  (*sub)->stop();
  const client::Stats st = (*sub)->stats();
  EXPECT_EQ(st.reconnects, 0u);
  // Acknowledged: the frames on the wire are far smaller than keys would be (5+ soldiers, keys
  // are ~300 bytes each).
  const double per_frame = double(wire) / double(frames - 5);
  std::printf("[ delta    ] Subscription: %zu frames, %zu poses decoded, %.0f bytes per frame on the wire\n", frames,
              poses, per_frame);
  EXPECT_LT(per_frame, 150.0 * double(poses) / double(frames));
}

}  // namespace
}  // namespace guff::test
