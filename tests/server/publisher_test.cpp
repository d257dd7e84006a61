// The publisher driven tick by tick over a real World of sample soldiers, no network: which
// streams are due, what interest picks, encode-once sharing, that frames decode to the world's
// pose, and that a warm publish allocates nothing.
#include "publisher.h"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <optional>
#include <vector>

#include "guff/client/delta.h"
#include "guff/playback/timing.h"
#include "guff/rig/mesh.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"
#include "server/publisher_fixture.h"
#include "type_catalogue.h"

namespace guff::test {
namespace {

using server::Interest;
using server::Publisher;
using server::StreamDesc;
using v1::PoseFormat;
using namespace publisher_fixture;

TEST(Publisher, ThirtyFpsIsDueOnEverySecondTickSixtyOnEveryTick) {
  Bench b(3);
  std::vector<StreamDesc> streams = {stream(30), stream(60), stream(120), stream(0)};
  RecordingSink sink(streams.size());
  for (int t = 0; t < 120; ++t) b.step(streams, sink);
  // 30 fps: the first tick (a new stream is due at once), then every tick its grid (aligned on
  // world time 0) advances: ticks 2, 4, ..., 120.
  ASSERT_EQ(sink.ticks(0).size(), 61u);
  EXPECT_EQ(sink.ticks(0)[0], 1u);
  for (size_t k = 1; k < sink.ticks(0).size(); ++k) EXPECT_EQ(sink.ticks(0)[k], 2 * k) << k;
  ASSERT_EQ(sink.ticks(1).size(), 120u);
  for (size_t k = 0; k < sink.ticks(1).size(); ++k) EXPECT_EQ(sink.ticks(1)[k], 1 + k) << k;
  // Faster than the tick rate: once a tick (there is nothing newer to send).
  EXPECT_EQ(sink.ticks(2).size(), 120u);
  // fps 0 (no report yet): never.
  EXPECT_TRUE(sink.ticks(3).empty());
}

TEST(Publisher, AnFpsChangeTakesEffectWithinOneOfItsFrames) {
  Bench b(2);
  std::vector<StreamDesc> streams = {stream(30)};
  RecordingSink sink(1);
  for (int t = 0; t < 10; ++t) b.step(streams, sink);  // ticks 1..10: frames at 1, 2, 4, 6, 8, 10
  EXPECT_EQ(sink.ticks(0), (std::vector<uint64_t>{1, 2, 4, 6, 8, 10}));
  streams[0].settings.fps = 60;  // takes effect on the next tick and stays
  for (int t = 0; t < 6; ++t) b.step(streams, sink);
  EXPECT_EQ(std::vector<uint64_t>(sink.ticks(0).begin() + 6, sink.ticks(0).end()),
            (std::vector<uint64_t>{11, 12, 13, 14, 15, 16}));
  // Down to 20: a frame at once, then on the 20 fps grid (every third tick: 18, 21, 24).
  streams[0].settings.fps = 20;
  for (int t = 0; t < 9; ++t) b.step(streams, sink);
  EXPECT_EQ(std::vector<uint64_t>(sink.ticks(0).begin() + 12, sink.ticks(0).end()),
            (std::vector<uint64_t>{17, 18, 21, 24}));
}

TEST(Publisher, InterestPicksIdsRadiusOrAll) {
  Bench b(6);  // soldiers at x = 0, 100, ..., 500, standing
  std::vector<StreamDesc> streams(4, stream(60));
  streams[1].settings.interest.kind = Interest::Kind::kIds;
  streams[1].settings.interest.ids = {b.ids[1], b.ids[4], 999999};  // an unknown id is skipped
  streams[2].settings.interest.kind = Interest::Kind::kRadius;
  streams[2].settings.interest.centre = Vec3(250.0f, 0.0f, 0.0f);
  streams[2].settings.interest.radius = 160.0f;              // x = 100..400 lie within
  streams[3].settings.interest.kind = Interest::Kind::kIds;  // an empty list: frames, no characters
  RecordingSink sink(streams.size());
  b.step(streams, sink);
  EXPECT_EQ(ids_of(sink.last(0)), b.ids);
  EXPECT_EQ(ids_of(sink.last(1)), (std::vector<uint32_t>{b.ids[1], b.ids[4]}));
  EXPECT_EQ(ids_of(sink.last(2)), (std::vector<uint32_t>{b.ids[1], b.ids[2], b.ids[3], b.ids[4]}));
  EXPECT_EQ(sink.ticks(3).size(), 1u);
  EXPECT_TRUE(sink.last(3).characters().empty());
  // A despawned character leaves every interest.
  ASSERT_TRUE(b.world.despawn(b.ids[4]));
  b.step(streams, sink);
  EXPECT_EQ(ids_of(sink.last(1)), (std::vector<uint32_t>{b.ids[1]}));
  EXPECT_EQ(ids_of(sink.last(2)), (std::vector<uint32_t>{b.ids[1], b.ids[2], b.ids[3]}));
}

TEST(Publisher, StreamsWithTheSameFormatAndRateShareOneEncoding) {
  const int n = 5;
  Bench b(n);
  ASSERT_EQ(soldier_type()->fps_ref(), 60.0);  // the arithmetic below assumes it
  std::vector<StreamDesc> streams = {stream(60, v1::POSE_LOCAL_F32), stream(60, v1::POSE_LOCAL_F32)};
  RecordingSink sink(4);
  EXPECT_EQ(b.step(streams, sink).encodings, size_t(n));  // two streams, one encoding each character
  EXPECT_EQ(b.publisher.encodes(), uint64_t(n));
  // Another format is another encoding; a 30 fps stream on a tick of its grid sees the tick's
  // own pose, so it shares the 60 fps streams' encodings.
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED));
  streams.push_back(stream(30, v1::POSE_LOCAL_F32));
  auto stats = b.step(streams, sink);
  EXPECT_EQ(stats.due_streams, 4u);
  EXPECT_EQ(stats.encodings, size_t(2 * n));
  EXPECT_EQ(b.publisher.encodes(), uint64_t(3 * n));
  // Frames of streams that share carry the same bytes.
  EXPECT_EQ(sink.last(0).characters(0).SerializeAsString(), sink.last(3).characters(0).SerializeAsString());
  EXPECT_EQ(sink.last(0).characters(0).SerializeAsString(), sink.last(1).characters(0).SerializeAsString());
  // 24 fps falls between ticks (a = 0.4): on its frames that are not on the tick's clock it sees
  // an earlier pose, an encoding of its own.
  std::vector<StreamDesc> slow = {stream(60, v1::POSE_LOCAL_F32), stream(24, v1::POSE_LOCAL_F32)};
  RecordingSink slow_sink(2);
  size_t own = 0, earlier = 0;
  for (int t = 0; t < 10; ++t) {
    const auto s = b.step(slow, slow_sink);
    if (s.due_streams < 2) continue;
    (s.encodings == size_t(n) ? own : earlier)++;
    if (s.encodings != size_t(n)) {
      EXPECT_EQ(s.encodings, size_t(2 * n));
    }
  }
  EXPECT_GT(own, 0u);
  EXPECT_GT(earlier, 0u);
}

void expect_pose(const world::World& world, const server::TypeCatalogue& types, const v1::CharacterFrame& c,
                 double fps) {
  const world::CharacterView v = world.view(c.id());
  ASSERT_NE(v.type, nullptr);
  const size_t joints = static_cast<size_t>(v.type->num_joints());
  EXPECT_EQ(c.type_index(), types.index_of(v.type));
  EXPECT_FLOAT_EQ(c.position().x(), v.world.translation.x);
  // The pose an observer at `fps` sees now: the tick's own when its grid falls on this tick (or
  // it is at least as fast as fps_ref), else an earlier one (World::sample_observed).
  const playback::ObserverClock observer(fps, v.type->fps_ref());
  const bool own = observer.factor() >= 1.0 || v.clock - observer.quantise(v.clock) < 1e-6;
  std::vector<Transform> local(v.local.begin(), v.local.end()), model(v.model.begin(), v.model.end());
  double clock = v.clock;
  if (!own) {
    world::ObserveScratch scratch;
    world::ObservedInfo info;
    ASSERT_TRUE(world.sample_observed(c.id(), fps, scratch, local, model, &info));
    clock = info.clock;
  }
  EXPECT_EQ(c.clock(), clock);
  std::vector<Transform> got(joints);
  switch (c.format()) {
    case v1::POSE_LOCAL_F32:
    case v1::POSE_MODEL_F32: {
      ASSERT_TRUE(net::decode_joints_f32(c.pose(), got));
      const auto& want = c.format() == v1::POSE_LOCAL_F32 ? local : model;
      for (size_t j = 0; j < joints; ++j) {
        EXPECT_EQ(got[j].translation, want[j].translation) << j;
        EXPECT_EQ(got[j].rotation, want[j].rotation) << j;
      }
      break;
    }
    case v1::POSE_JOINTS_QUANTIZED: {
      ASSERT_TRUE(net::decode_joints_quantized(c.pose(), types.bind_local(c.type_index()), got));
      for (size_t j = 0; j < joints; ++j) {
        EXPECT_LE(rotation_angle_between(got[j].rotation, local[j].rotation), net::kMaxRotationError) << j;
        EXPECT_LE(glm::length(got[j].translation - local[j].translation), 0.01f) << j;
      }
      break;
    }
    case v1::POSE_VERTICES_F32:
    case v1::POSE_VERTICES_Q16: {
      const size_t n = static_cast<size_t>(v.type->mesh()->num_vertices());
      std::vector<Vec3> want(n), vertices(n);
      world::SkinScratch skin;
      ASSERT_TRUE(world.skin(c.id(), own ? 0.0 : fps, want, skin));
      Aabb box;
      for (const Vec3& p : want) box.add(p);
      const bool f32 = c.format() == v1::POSE_VERTICES_F32;
      ASSERT_TRUE(f32 ? net::decode_vertices_f32(c.pose(), vertices) : net::decode_vertices_q16(c.pose(), vertices));
      const float tol = f32 ? 0.0f : glm::length(box.size()) / 65535.0f + 1e-4f;
      float worst = 0.0f;
      for (size_t i = 0; i < n; ++i) worst = std::max(worst, glm::length(vertices[i] - want[i]));
      EXPECT_LE(worst, tol);
      break;
    }
    default: EXPECT_TRUE(c.pose().empty());
  }
}

TEST(Publisher, FramesDecodeToTheWorldsPose) {
  Bench b(3, 2, "patrol");
  const PoseFormat formats[] = {v1::POSE_NONE,         v1::POSE_LOCAL_F32,
                                v1::POSE_MODEL_F32,    v1::POSE_JOINTS_QUANTIZED,
                                v1::POSE_VERTICES_F32, v1::POSE_VERTICES_Q16};
  std::vector<StreamDesc> streams;
  for (PoseFormat f : formats) streams.push_back(stream(60, f));
  for (PoseFormat f : formats) streams.push_back(stream(24, f));  // often between ticks: earlier poses
  streams[3].drops = 7;
  RecordingSink sink(streams.size());
  for (int t = 1; t <= 40; ++t) {
    b.step(streams, sink);
    for (size_t s = 0; s < streams.size(); ++s) {
      if (sink.ticks(s).empty() || sink.ticks(s).back() != b.world.tick_count()) continue;
      SCOPED_TRACE(testing::Message() << "tick " << t << " stream " << s);
      const v1::Frame& f = sink.last(s);
      EXPECT_EQ(f.server_time(), b.world.time());
      EXPECT_EQ(f.sampled_unix_ns(), 1234567);
      EXPECT_EQ(f.drops(), s == 3 ? 7u : 0u);
      ASSERT_EQ(ids_of(f), b.ids);
      for (const auto& c : f.characters()) {
        EXPECT_EQ(c.format(), streams[s].settings.format);
        expect_pose(b.world, b.types, c, streams[s].settings.fps);
      }
    }
  }
}

TEST(Publisher, CopyCharacterFrameCopiesEveryField) {
  // The copy is written field by field (Clear would free the position): a field added to the
  // proto must be added there too.
  const auto* d = v1::CharacterFrame::descriptor();
  EXPECT_EQ(d->field_count(), server::kCharacterFrameFields);
  v1::CharacterFrame from;
  const auto* r = from.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    const int v = i + 2;
    switch (f->cpp_type()) {
      case google::protobuf::FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(&from, f, static_cast<uint32_t>(v)); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_INT32: r->SetInt32(&from, f, -v); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(&from, f, v + 0.5); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_FLOAT:
        r->SetFloat(&from, f, static_cast<float>(v) + 0.25f);
        break;
      case google::protobuf::FieldDescriptor::CPPTYPE_ENUM: r->SetEnumValue(&from, f, 3); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_STRING: r->SetString(&from, f, "pose bytes"); break;
      case google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE: {
        v1::Vec3* p = from.mutable_position();
        p->set_x(1.0f);
        p->set_y(2.0f);
        p->set_z(3.0f);
        break;
      }
      default: ADD_FAILURE() << "unexpected field type of " << f->name();
    }
  }
  v1::CharacterFrame to;
  to.set_pose("something longer that was there before");
  server::copy_character_frame(from, to);
  EXPECT_EQ(to.SerializeAsString(), from.SerializeAsString());
}

// Allocation counters on every pool thread (AllocationCounter counts its own thread).
TEST(Publisher, AWarmPublishAllocatesNothing) {
  Bench b(8, 2, "patrol");
  std::vector<StreamDesc> streams;
  for (PoseFormat f : {v1::POSE_NONE, v1::POSE_LOCAL_F32, v1::POSE_MODEL_F32, v1::POSE_JOINTS_QUANTIZED,
                       v1::POSE_VERTICES_F32, v1::POSE_VERTICES_Q16}) {
    streams.push_back(stream(60, f));
    streams.push_back(stream(24, f));  // observed poses between ticks
  }
  streams.push_back(stream(30, v1::POSE_LOCAL_F32));
  streams.back().settings.interest.kind = Interest::Kind::kIds;
  streams.back().settings.interest.ids = {b.ids[2], b.ids[5]};
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED));
  streams.back().settings.interest.kind = Interest::Kind::kRadius;
  streams.back().settings.interest.radius = 350.0f;
  // Delta streams acknowledging every frame (so their records are deltas against a history).
  const size_t first_delta = streams.size();
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA));
  streams.push_back(stream(24, v1::POSE_JOINTS_QUANTIZED_DELTA));
  streams.push_back(stream(60, v1::POSE_STATE));  // state deltas against acknowledged frames too
  streams.push_back(stream(24, v1::POSE_STATE));
  // Compact headers (their pick slots alternate with full-header ones: positions handed back and forth).
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA));
  streams.back().settings.compact_header = true;
  streams.push_back(stream(24, v1::POSE_STATE));
  streams.back().settings.compact_header = true;
  RecordingSink sink(streams.size());
  const auto acknowledge = [&] {
    for (size_t k = first_delta; k < streams.size(); ++k)
      if (!sink.ticks(k).empty()) streams[k].ack_tick = sink.ticks(k).back();
  };
  PoolCounters counters(b.pool);
  // Control: the first publish builds its buffers, and the counters see it on the pool.
  b.world.tick(1.0 / kTickRate);
  counters.start();
  b.publisher.publish(b.world, streams, 1, sink);
  EXPECT_GT(counters.stop(), 0u) << "the counters cannot see the publisher's allocations";
  for (int t = 0; t < 60; ++t) {  // warm-up: every buffer at its size
    acknowledge();
    b.step(streams, sink);
  }
  EXPECT_EQ(count_warm_allocations(b, streams, sink, counters, 120, acknowledge), 0u);
  EXPECT_EQ(sink.ticks(0).size(), 181u);                    // and the frames did go out
  EXPECT_GT(streams[first_delta].delta.deltas, 170u * 8u);  // as deltas
  EXPECT_GT(streams[first_delta + 1].delta.deltas, 60u * 8u);
  EXPECT_GT(streams[first_delta + 2].delta.deltas, 170u * 8u);
  EXPECT_GT(streams[first_delta + 3].delta.deltas, 60u * 8u);
  EXPECT_GT(streams[first_delta + 4].delta.deltas, 170u * 8u);
  EXPECT_GT(streams[first_delta + 5].delta.deltas, 60u * 8u);
}

// A client that decodes every frame in order (ClientReport.decodes_every_frame, what the SDK and the
// viewer say) gets deltas against the last frame the transport started writing, however late its
// acknowledgements: on a congested link they lag by more than the 16 frames the history holds.
TEST(Publisher, InOrderClientsGetDeltasAgainstTheLastWrittenFrame) {
  Bench b(3, 1, "patrol");
  std::vector<StreamDesc> streams = {stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA),
                                     stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA)};
  streams[0].settings.decodes_every_frame = true;
  RecordingSink sink(2);
  client::DeltaResolver resolver;
  size_t deltas = 0, keys_other = 0;
  for (int t = 0; t < 40; ++t) {
    b.step(streams, sink);
    const v1::Frame f = sink.last(0), g = sink.last(1);
    for (const auto& c : f.characters()) {
      net::JointsRecordHeader h;
      ASSERT_TRUE(net::read_joints_record_header(c.pose(), h));
      if (t == 0) {
        EXPECT_FALSE(h.delta);
      } else {
        ASSERT_TRUE(h.delta) << "frame " << t;
        EXPECT_EQ(f.tick() - h.ticks, streams[0].written_tick) << "the baseline is the last frame written";
        ++deltas;
      }
    }
    for (const auto& c : g.characters()) {
      net::JointsRecordHeader h;
      ASSERT_TRUE(net::read_joints_record_header(c.pose(), h));
      keys_other += h.delta ? 0 : 1;
    }
    v1::Frame copy = f;
    const client::DeltaResolution r = resolver.resolve(copy);
    EXPECT_EQ(r.unresolved, 0u);
    // The transport wrote it (no acknowledgement ever arrives); the other stream says nothing
    // about its decoding and gets keys although its frames were written too.
    streams[0].written_tick = f.tick();
    streams[1].written_tick = g.tick();
  }
  EXPECT_EQ(deltas, 39u * 3u);
  EXPECT_EQ(keys_other, 40u * 3u);
}

// POSE_STATE streams that acknowledge get delta records against the acknowledged frame's states;
// decoded against the states the client holds they are exactly the absolute records' states (a
// stream that never acknowledges gets those).
TEST(Publisher, StateStreamsDeltaAgainstTheAcknowledgedFrame) {
  Bench b(4, 1, "patrol");
  std::vector<StreamDesc> streams = {stream(30, v1::POSE_STATE), stream(30, v1::POSE_STATE)};
  RecordingSink sink(2);
  const auto& seqs = b.world.view(b.ids[0]).type->sequences();
  std::map<std::pair<uint64_t, uint32_t>, world::AnimState> held;  // the client's: (tick, id) -> state
  size_t deltas = 0, absolute = 0, delta_bytes = 0;
  std::vector<Transform> frozen(64);
  for (int t = 0; t < 120; ++t) {
    b.step(streams, sink);
    if (sink.ticks(0).empty() || sink.ticks(0).back() != b.world.tick_count()) continue;
    const v1::Frame acked = sink.last(0), plain = sink.last(1);
    ASSERT_EQ(acked.characters_size(), plain.characters_size());
    for (int i = 0; i < acked.characters_size(); ++i) {
      const auto& a = acked.characters(i);
      const auto& p = plain.characters(i);
      net::AnimStateHeader h, hp;
      ASSERT_TRUE(net::read_anim_state_header(a.pose(), h));
      ASSERT_TRUE(net::read_anim_state_header(p.pose(), hp));
      EXPECT_FALSE(hp.delta) << "never acknowledged: absolute";
      const world::AnimState* base = nullptr;
      if (h.delta) {
        const auto it = held.find({acked.tick() - h.ticks, a.id()});
        ASSERT_NE(it, held.end()) << "a delta against a frame the client does not hold";
        base = &it->second;
        ++deltas;
        delta_bytes += a.pose().size();
      } else {
        ++absolute;
      }
      world::AnimState got, want;
      ASSERT_EQ(net::decode_anim_state(a.pose(), seqs, base, got, frozen), net::StateDecode::kOk);
      ASSERT_EQ(net::decode_anim_state(p.pose(), seqs, nullptr, want, frozen), net::StateDecode::kOk);
      EXPECT_TRUE(world::same_anim_state(got, want)) << "tick " << acked.tick() << " id " << a.id();
      held[{acked.tick(), a.id()}] = got;
    }
    streams[0].ack_tick = acked.tick();  // acknowledged at once
  }
  EXPECT_EQ(absolute, 4u) << "only the first frame has no acknowledged baseline";
  EXPECT_GT(deltas, 50u * 4u);
  std::printf("[ state    ] publisher: %zu delta records, %.2f bytes each\n", deltas,
              deltas ? double(delta_bytes) / double(deltas) : 0.0);
}

// A delta stream (docs/network.md "Acknowledgements"): keys until a frame is acknowledged, then
// deltas against it that resolve (client::DeltaResolver) to the poses of keys; keys again once the
// acknowledged frame has left the 16-frame history or the client reports a missing baseline.
TEST(Publisher, DeltaStreamsDeltaAgainstTheAcknowledgedFrameWhileTheyHoldIt) {
  Bench b(3, 1, "patrol");
  std::vector<StreamDesc> streams = {stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA)};
  RecordingSink sink(1);
  client::DeltaResolver resolver;
  struct Kinds {
    size_t keys = 0, deltas = 0;
  };
  const auto publish = [&] {
    b.step(streams, sink);
    v1::Frame f = sink.last(0);
    Kinds k;
    for (const auto& c : f.characters()) {
      net::JointsRecordHeader h;
      EXPECT_TRUE(net::read_joints_record_header(c.pose(), h));
      if (h.delta) {
        ++k.deltas;
        EXPECT_EQ(f.tick() - h.ticks, streams[0].ack_tick) << "the baseline is the acknowledged frame";
      } else {
        ++k.keys;
      }
    }
    const client::DeltaResolution r = resolver.resolve(f);
    EXPECT_EQ(r.unresolved, 0u);
    EXPECT_EQ(r.malformed, 0u);
    return std::make_pair(k, f.tick());
  };
  auto [k0, t0] = publish();
  EXPECT_EQ(k0.keys, 3u) << "nothing acknowledged yet";
  EXPECT_EQ(publish().first.keys, 3u);
  streams[0].ack_tick = t0;
  for (int i = 0; i < 15; ++i) {  // t0 stays one of the last 16 frames for 15 more frames
    const Kinds k = publish().first;
    EXPECT_EQ(k.deltas, 3u) << "frame " << i << " after the acknowledgement";
  }
  EXPECT_EQ(publish().first.keys, 3u) << "t0 has left the history: keys";
  auto [k1, t1] = publish();
  streams[0].ack_tick = t1;
  EXPECT_EQ(publish().first.deltas, 3u);
  streams[0].missing_baselines = 1;  // the client says it lacks one
  EXPECT_EQ(publish().first.keys, 3u) << "a missing baseline forgets them all";
  EXPECT_EQ(publish().first.keys, 3u) << "still nothing acknowledged since";
  auto [k2, t2] = publish();
  streams[0].ack_tick = t2;
  EXPECT_EQ(publish().first.deltas, 3u);
  // A resolved delta decodes to exactly the key of the same pose: publish a key stream beside it.
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED_DELTA));  // never acknowledged: keys
  RecordingSink two(2);
  b.world.tick(1.0 / kTickRate);
  b.publisher.publish(b.world, streams, 1, two);
  v1::Frame delta = two.last(0), key = two.last(1);
  ASSERT_EQ(resolver.resolve(delta).deltas, 3u);
  ASSERT_EQ(delta.characters_size(), key.characters_size());
  for (int i = 0; i < delta.characters_size(); ++i)
    EXPECT_EQ(delta.characters(i).pose(), key.characters(i).pose()) << "character " << i;
}

TEST(Publisher, FramesAreTheBytesProtobufSerializes) {
  // The frames are assembled from shared records; what a client receives must be byte for byte
  // the old path's Frame::SerializeAsString (fields in number order, zero values omitted). Parse
  // each frame and serialize it again: the same bytes, for every format, interest and rate, with
  // and without drops, with a negative sampled clock.
  Bench b(6, 2, "patrol");
  std::vector<StreamDesc> streams;
  for (PoseFormat f : {v1::POSE_NONE, v1::POSE_LOCAL_F32, v1::POSE_MODEL_F32, v1::POSE_JOINTS_QUANTIZED,
                       v1::POSE_VERTICES_F32, v1::POSE_VERTICES_Q16, v1::POSE_JOINTS_QUANTIZED_DELTA}) {
    streams.push_back(stream(60, f));
    streams.push_back(stream(24, f));
  }
  streams[12].ack_tick = 1;  // a delta stream whose acknowledgement names the first tick (deltas, then keys)
  streams.push_back(stream(30, v1::POSE_JOINTS_QUANTIZED));  // ids out of update order: one range each
  streams.back().settings.interest.kind = Interest::Kind::kIds;
  streams.back().settings.interest.ids = {b.ids[5], b.ids[0], b.ids[3]};
  std::sort(streams.back().settings.interest.ids.begin(), streams.back().settings.interest.ids.end());
  streams.push_back(stream(60, v1::POSE_LOCAL_F32));
  streams.back().settings.interest.kind = Interest::Kind::kRadius;
  streams.back().settings.interest.centre = Vec3(250.0f, 0.0f, 0.0f);
  streams.back().settings.interest.radius = 160.0f;
  streams.back().drops = 3;
  streams.push_back(stream(60, v1::POSE_JOINTS_QUANTIZED));  // an empty interest: head and tail only
  streams.back().settings.interest.kind = Interest::Kind::kIds;
  RecordingSink sink(streams.size());
  size_t checked = 0;
  for (int t = 0; t < 12; ++t) {
    b.world.tick(1.0 / kTickRate);
    b.publisher.publish(b.world, streams, t % 2 ? -987654321 : 1700000000123456789, sink);
    for (size_t s = 0; s < streams.size(); ++s) {
      if (sink.ticks(s).empty() || sink.ticks(s).back() != b.world.tick_count()) continue;
      SCOPED_TRACE(testing::Message() << "tick " << t << " stream " << s);
      const v1::Frame& f = sink.last(s);
      EXPECT_EQ(f.tick(), b.world.tick_count());
      EXPECT_EQ(f.fps(), streams[s].settings.fps);
      EXPECT_EQ(f.drops(), streams[s].drops);
      EXPECT_EQ(f.SerializeAsString(), sink.bytes(s));
      // And the old path: a Frame filled field by field (copy_character_frame) and serialized.
      v1::Frame old;
      old.set_tick(f.tick());
      old.set_server_time(f.server_time());
      old.set_sampled_unix_ns(f.sampled_unix_ns());
      old.set_drops(f.drops());
      old.set_fps(f.fps());
      for (const auto& c : f.characters()) server::copy_character_frame(c, *old.add_characters());
      EXPECT_EQ(old.SerializeAsString(), sink.bytes(s));
      ++checked;
    }
  }
  EXPECT_GT(checked, 12u * 10u);
  EXPECT_EQ(ids_of(sink.last(14)), (std::vector<uint32_t>{b.ids[0], b.ids[3], b.ids[5]}));
}

TEST(Publisher, AGreedyStreamSkipsFramesAndTheOthersKeepTheirRate) {
  // A budget of 40 KB a tick: a stream of every character's skinned vertices (60 fps) asks for
  // far more; a 30 fps stream of two characters' joints asks for little and gets every frame.
  server::PublisherLimits limits = server::PublisherLimits::defaults();
  limits.tick_bytes = 40 * 1024;
  Bench b(8, 2, "patrol", limits);
  std::vector<StreamDesc> streams = {stream(60, v1::POSE_VERTICES_Q16), stream(30, v1::POSE_JOINTS_QUANTIZED)};
  streams[1].settings.interest.kind = Interest::Kind::kIds;
  streams[1].settings.interest.ids = {b.ids[1], b.ids[6]};
  RecordingSink sink(streams.size());
  size_t skipped = 0;
  const int ticks = 120;
  for (int t = 0; t < ticks; ++t) skipped += b.step(streams, sink).skipped;
  // The healthy stream: every frame of its grid (the first tick, then every second one).
  EXPECT_EQ(sink.ticks(1).size(), size_t(1 + ticks / 2));
  EXPECT_EQ(sink.last(1).drops(), 0u);
  // The greedy one: about budget / frame of its 120 frames, and its drops say how many it lost.
  const size_t frame = sink.bytes(0).size();
  ASSERT_GT(frame, limits.tick_bytes);
  const size_t got = sink.ticks(0).size();
  EXPECT_LT(got, size_t(ticks) / 2);
  EXPECT_GE(got, size_t(ticks) * limits.tick_bytes / frame / 2);
  EXPECT_EQ(streams[0].schedule.skipped, size_t(ticks) - got);
  EXPECT_EQ(skipped, size_t(ticks) - got);
  EXPECT_GE(sink.last(0).drops() + 1, streams[0].schedule.skipped);  // the last frame's count, then more skips
  EXPECT_GT(sink.last(0).drops(), 0u);
  // Control: the default budget serves both in full.
  Bench wide(8, 2, "patrol");
  std::vector<StreamDesc> again = {stream(60, v1::POSE_VERTICES_Q16), stream(30, v1::POSE_JOINTS_QUANTIZED)};
  RecordingSink all(again.size());
  for (int t = 0; t < ticks; ++t) wide.step(again, all);
  EXPECT_EQ(all.ticks(0).size(), size_t(ticks));
  EXPECT_EQ(again[0].schedule.skipped, 0u);
}

TEST(Publisher, StreamsOverTheVertexOrFrameLimitAreRefusedBeforeEncoding) {
  server::PublisherLimits limits = server::PublisherLimits::defaults();
  limits.max_vertex_characters = 3;
  limits.max_frame_bytes = 4000;
  Bench b(5, 1, "idle", limits);
  std::vector<StreamDesc> streams = {stream(60, v1::POSE_VERTICES_Q16), stream(60, v1::POSE_LOCAL_F32),
                                     stream(60, v1::POSE_VERTICES_Q16), stream(60, v1::POSE_JOINTS_QUANTIZED)};
  streams[2].settings.interest.kind = Interest::Kind::kIds;  // 1 character: within both limits? (vertices ~ 30 KB)
  streams[2].settings.interest.ids = {b.ids[0]};
  streams[3].settings.interest.kind = Interest::Kind::kIds;
  streams[3].settings.interest.ids = {b.ids[0], b.ids[1]};
  RecordingSink sink(streams.size());
  const auto first = b.step(streams, sink);
  for (int t = 0; t < 5; ++t) b.step(streams, sink);
  ASSERT_EQ(sink.refusals(0).size(), 1u);  // once, then never due again
  EXPECT_EQ(sink.refusals(0)[0].kind, server::Refusal::Kind::kTooManyVertexCharacters);
  EXPECT_EQ(sink.refusals(0)[0].characters, 5u);
  ASSERT_EQ(sink.refusals(1).size(), 1u);
  EXPECT_EQ(sink.refusals(1)[0].kind, server::Refusal::Kind::kFrameTooLarge);
  EXPECT_GT(sink.refusals(1)[0].bytes, limits.max_frame_bytes);
  ASSERT_EQ(sink.refusals(2).size(), 1u);  // one skinned soldier is over 4000 bytes
  EXPECT_EQ(sink.refusals(2)[0].kind, server::Refusal::Kind::kFrameTooLarge);
  EXPECT_TRUE(sink.ticks(0).empty());
  EXPECT_TRUE(sink.ticks(1).empty());
  EXPECT_TRUE(sink.ticks(2).empty());
  EXPECT_EQ(sink.ticks(3).size(), 6u);  // the small stream is untouched
  EXPECT_TRUE(sink.refusals(3).empty());
  EXPECT_EQ(first.encodings, 2u);  // the refused streams' characters were never encoded
}

}  // namespace
}  // namespace guff::test
