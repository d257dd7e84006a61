// guff::client::LocalSampler ("sample locally", guff/client/sample_locally.h): over the scripted
// demo minute, a client that receives state records (delta against the last one) and samples them
// with the clips payload gets exactly what a POSE_LOCAL_F32 client decodes with PoseDecoder: the
// local joints, the model joints and the palette, bit for bit. Baselines it lacks are reported, it
// allocates nothing once warm, and bad payloads are refused.
#include "guff/client/sample_locally.h"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <optional>

#include "guff/client/pose.h"
#include "guff/playback/timing.h"
#include "guff/wire/anim_clips_codec.h"
#include "guff/wire/pose_codec.h"
#include "support/alloc_counter.h"
#include "wire/anim_state_tiny.h"
#include "world/anim_state_demo.h"
#include "world/soldier.h"

namespace guff::client {
namespace {

template <typename T>
bool same_bits(std::span<const T> a, std::span<const T> b) {
  return a.size() == b.size() && !a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

guff::v1::ListTypesReply list_types(const world::CharacterType& type) {
  guff::v1::ListTypesReply reply;
  auto* info = reply.add_types();
  info->set_name(type.name());
  info->set_fps_ref(type.fps_ref());
  const Skeleton& sk = type.skeleton();
  for (int j = 0; j < sk.num_joints(); ++j) {
    info->add_joint_names(sk.names()[size_t(j)]);
    info->add_parents(sk.parents()[size_t(j)]);
    const Transform& b = sk.bind_local()[size_t(j)];
    for (float f :
         {b.translation.x, b.translation.y, b.translation.z, b.rotation.x, b.rotation.y, b.rotation.z, b.rotation.w})
      info->add_bind_local(f);
  }
  for (const auto& s : type.sequences()) info->add_sequences(s.name());
  return reply;
}

bool sees_own_pose(const world::CharacterView& v, double fps) {
  const playback::ObserverClock observer(fps, v.type->fps_ref());
  return observer.factor() >= 1.0 || v.clock - observer.quantise(v.clock) < 1e-6;
}

TEST(SampleLocally, DemoMinuteMatchesPoseLocalF32Decoding) {
  test::DemoMinute demo;
  const auto type = test::soldier_type();
  auto table = TypeTable::build(list_types(*type));
  ASSERT_TRUE(table.ok()) << table.error().to_string();
  const TypeInfo& info = *table->at(0);
  auto payload = net::encode_type_clips(*type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  LocalSampler sampler;
  ASSERT_TRUE(sampler.add_type(info, *payload).ok());
  EXPECT_EQ(sampler.clips_hash(0), net::stored_type_clips_hash(*payload));
  ASSERT_NE(sampler.type(0), nullptr);
  EXPECT_EQ(sampler.type(1), nullptr);

  std::map<world::CharacterId, std::pair<uint64_t, world::AnimState>> last_sent;
  world::ObserveScratch observe;
  std::vector<Transform> observed(size_t(type->num_joints()));
  PoseDecoder decoder;
  guff::v1::CharacterFrame frame;
  frame.set_type_index(0);
  frame.set_format(guff::v1::POSE_LOCAL_F32);
  std::string record;
  size_t checked = 0, warm_allocations = 0, deltas = 0;
  while (demo.step()) {
    if (demo.w.tick_count() % 2 != 0) continue;
    const uint64_t tick = demo.w.tick_count();
    for (world::CharacterId id : demo.ids) {
      const world::CharacterView v = demo.w.view(id);
      if (v.type == nullptr) continue;
      // Server: the state as the publisher would sample it, a delta against the last one sent.
      const bool own = sees_own_pose(v, 30.0);
      world::AnimState s;
      ASSERT_TRUE(demo.w.anim_state(id, own ? 0.0 : 30.0, s));
      record.clear();
      const auto last = last_sent.find(id);
      if (last != last_sent.end()) {
        ASSERT_TRUE(net::encode_anim_state_delta(type->sequences(), s, last->second.second,
                                                 uint32_t(tick - last->second.first), record));
        ++deltas;
      } else {
        ASSERT_TRUE(net::encode_anim_state(type->sequences(), s, record));
      }
      last_sent[id] = {tick, s};
      std::span<const Transform> local = v.local;
      if (!own) {
        ASSERT_TRUE(demo.w.sample_observed(id, 30.0, observe, observed));
        local = observed;
      }
      frame.mutable_pose()->clear();
      net::encode_joints_f32(local, *frame.mutable_pose());
      // Client: the POSE_LOCAL_F32 decoding, and the state sampled locally.
      ASSERT_EQ(decoder.decode(info, frame), DecodeStatus::kOk);
      const bool warm = sampler.newest_tick(id) != 0 && tick > 600;
      std::optional<test::AllocationCounter> counter;
      if (warm) counter.emplace();
      ASSERT_EQ(sampler.receive(0, id, tick, record), net::StateDecode::kOk) << "tick " << tick;
      const auto model = sampler.model();
      const auto palette = sampler.palette_3x4();
      const auto palette4 = sampler.palette_4x4();
      if (warm) warm_allocations += counter->count();
      ASSERT_TRUE(same_bits(sampler.local(), decoder.local())) << "tick " << tick << " character " << id;
      ASSERT_TRUE(same_bits(model, decoder.model())) << "tick " << tick;
      ASSERT_TRUE(same_bits(palette, decoder.palette_3x4())) << "tick " << tick;
      ASSERT_TRUE(same_bits(palette4, decoder.palette_4x4())) << "tick " << tick;
      ASSERT_NE(sampler.state(), nullptr);
      EXPECT_TRUE(world::same_anim_state(*sampler.state(), s));
      EXPECT_EQ(sampler.newest_tick(id), tick);
      ++checked;
    }
  }
  EXPECT_GT(checked, 6u * 1700u);
  EXPECT_GT(deltas, checked - 10);
  EXPECT_EQ(warm_allocations, 0u);
  // The counter counts where it is used above.
  test::AllocationCounter control;
  sampler.forget(demo.ids[0]);
  ASSERT_EQ(sampler.receive(0, demo.ids[0], 1, std::string_view("\x01\x00", 2)), net::StateDecode::kInvalid);
  EXPECT_GT(control.count(), 0u);
}

TEST(SampleLocally, MissingBaselinesAreReported) {
  const auto type = test::tiny_type();
  guff::v1::ListTypesReply reply = list_types(*type);
  auto table = TypeTable::build(reply);
  ASSERT_TRUE(table.ok()) << table.error().to_string();
  LocalSampler sampler(2);
  ASSERT_TRUE(sampler.add_type(*table->at(0), *net::encode_type_clips(*type)).ok());
  const auto seqs = type->sequences();
  world::AnimState s;
  s.core.current = {0, 1.0, false};
  s.step = 1.0;
  std::string abs, delta;
  ASSERT_TRUE(net::encode_anim_state(seqs, s, abs));
  ASSERT_TRUE(net::encode_anim_state_delta(seqs, world::advance_anim_state(seqs, s, 2), s, 2, delta));
  // A delta before its baseline: refused, nothing kept.
  EXPECT_EQ(sampler.receive(0, 7, 12, delta), net::StateDecode::kNoBaseline);
  EXPECT_TRUE(sampler.local().empty());
  EXPECT_EQ(sampler.newest_tick(7), 0u);
  ASSERT_EQ(sampler.receive(0, 7, 10, abs), net::StateDecode::kOk);
  ASSERT_EQ(sampler.receive(0, 7, 12, delta), net::StateDecode::kOk);
  EXPECT_EQ(sampler.newest_tick(7), 12u);
  // A history of 2: tick 10 is still there after one more record, gone after two.
  world::AnimState s14 = world::advance_anim_state(seqs, s, 4);
  std::string d14, d16;
  ASSERT_TRUE(net::encode_anim_state_delta(seqs, s14, s, 4, d14));
  ASSERT_EQ(sampler.receive(0, 7, 14, d14), net::StateDecode::kOk);
  ASSERT_TRUE(net::encode_anim_state_delta(seqs, world::advance_anim_state(seqs, s, 6), s, 6, d16));
  ASSERT_EQ(sampler.receive(0, 7, 16, d16), net::StateDecode::kOk);  // the oldest but the baseline goes: 12
  std::string d18, d20;
  ASSERT_TRUE(net::encode_anim_state_delta(seqs, world::advance_anim_state(seqs, s, 8),
                                           world::advance_anim_state(seqs, s, 6), 2, d18));
  ASSERT_EQ(sampler.receive(0, 7, 18, d18), net::StateDecode::kOk);  // against 16: 10 goes
  ASSERT_TRUE(net::encode_anim_state_delta(seqs, world::advance_anim_state(seqs, s, 10), s, 10, d20));
  EXPECT_EQ(sampler.receive(0, 7, 20, d20), net::StateDecode::kNoBaseline);
  EXPECT_EQ(sampler.newest_tick(7), 18u);
  // Another character, an unknown type, garbage.
  EXPECT_EQ(sampler.receive(0, 8, 12, delta), net::StateDecode::kNoBaseline);
  EXPECT_EQ(sampler.receive(3, 7, 22, abs), net::StateDecode::kInvalid);
  EXPECT_EQ(sampler.receive(0, 7, 22, "\x05"), net::StateDecode::kMalformed);
  EXPECT_EQ(sampler.local().size(), 0u);
}

TEST(SampleLocally, BadPayloadsAreRefused) {
  const auto tiny = test::tiny_type();
  auto table = TypeTable::build(list_types(*tiny));
  ASSERT_TRUE(table.ok());
  LocalSampler sampler;
  std::string payload = *net::encode_type_clips(*tiny);
  // The soldier's clips for the tiny type: the joint counts differ.
  auto wrong = sampler.add_type(*table->at(0), *net::encode_type_clips(*test::soldier_type()));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("skeleton"), std::string::npos) << wrong.error().message;
  payload[10] ^= 1;
  EXPECT_FALSE(sampler.add_type(*table->at(0), payload).ok());
  EXPECT_EQ(sampler.type(0), nullptr);
  // A payload of another type with the same skeleton.
  guff::v1::ListTypesReply renamed = list_types(*tiny);
  renamed.mutable_types(0)->set_name("other");
  auto other = TypeTable::build(renamed);
  ASSERT_TRUE(other.ok());
  auto named = sampler.add_type(*other->at(0), *net::encode_type_clips(*tiny));
  ASSERT_FALSE(named.ok());
  EXPECT_NE(named.error().message.find("\"tiny\""), std::string::npos) << named.error().message;
}

}  // namespace
}  // namespace guff::client
