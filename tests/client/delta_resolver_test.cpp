// guff::client::DeltaResolver (guff/client/delta.h): frames of delta records, made by the codec
// from the sample soldier's clips, resolve to keys whose poses are exactly those of keys of the same
// poses; a frame whose baseline is unknown is left for kNeedsBaseline and asks for keys; once warm,
// resolving allocates nothing (the Subscription's library thread does it for every frame).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "guff/client/delta.h"
#include "guff/client/pose.h"
#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/sample/soldier.h"
#include "guff/wire/joints_delta_codec.h"
#include "support/alloc_counter.h"

namespace guff::client {
namespace {

// Frames of `characters` soldiers playing the walk at 30 fps, tick t = 1..n: a key in the first,
// then deltas against the frame before (as a server whose every frame is acknowledged sends them).
struct Made {
  std::vector<guff::v1::Frame> frames;  // as sent
  std::vector<guff::v1::Frame> keys;    // the same poses as keys
  std::vector<Transform> bind;
};
Made make_frames(int n, int characters) {
  Made m;
  auto type = config::sample_character_type(sample::make_soldier());
  EXPECT_TRUE(type.ok());
  const auto& t = **type;
  m.bind.assign(t.skeleton().bind_local().begin(), t.skeleton().bind_local().end());
  const Clip& clip = t.sequences()[static_cast<size_t>(t.find_sequence("walk"))].clip();
  const float step = net::joints_delta_step(40.0f);
  const size_t nj = m.bind.size();
  std::vector<std::vector<net::JointCode>> prev(static_cast<size_t>(characters), std::vector<net::JointCode>(nj));
  std::vector<net::JointCode> codes(nj);
  std::vector<Transform> pose(nj);
  for (int tick = 1; tick <= n; ++tick) {
    guff::v1::Frame f, k;
    f.set_tick(static_cast<uint64_t>(tick));
    k.set_tick(static_cast<uint64_t>(tick));
    for (int c = 0; c < characters; ++c) {
      SampleJob job;
      job.clip = &clip;
      job.position = std::fmod(0.8f * static_cast<float>(tick + 7 * c), clip.last_position());
      job.output = pose;
      EXPECT_TRUE(job.run());
      net::quantize_joints(pose, m.bind, step, codes);
      for (guff::v1::Frame* g : {&f, &k}) {
        guff::v1::CharacterFrame* ch = g->add_characters();
        ch->set_id(static_cast<uint32_t>(10 + c));
        ch->set_format(guff::v1::POSE_JOINTS_QUANTIZED_DELTA);
        ch->mutable_position()->set_x(1.0f);
        if (g == &k || tick == 1) net::encode_joints_key(codes, step, *ch->mutable_pose());
        else net::encode_joints_delta(codes, prev[static_cast<size_t>(c)], step, 1, *ch->mutable_pose());
      }
      prev[static_cast<size_t>(c)] = codes;
    }
    m.frames.push_back(std::move(f));
    m.keys.push_back(std::move(k));
  }
  return m;
}

TEST(DeltaResolver, ResolvesDeltasToTheKeysOfTheSamePoses) {
  const Made m = make_frames(40, 4);
  DeltaResolver r;
  for (size_t i = 0; i < m.frames.size(); ++i) {
    guff::v1::Frame f = m.frames[i];
    const DeltaResolution res = r.resolve(f);
    EXPECT_EQ(res.ack_tick, f.tick());
    EXPECT_FALSE(res.missing);
    EXPECT_EQ(i == 0 ? res.keys : res.deltas, 4u);
    for (int c = 0; c < f.characters_size(); ++c)
      EXPECT_EQ(f.characters(c).pose(), m.keys[i].characters(c).pose()) << "frame " << i << " character " << c;
  }
}

TEST(DeltaResolver, AFrameWithoutItsBaselineAsksForKeysAndDecodersSaySo) {
  const Made m = make_frames(4, 2);
  DeltaResolver r;
  guff::v1::Frame f0 = m.frames[0], f2 = m.frames[2];  // frame 1 (tick 2) never arrives
  r.resolve(f0);
  const DeltaResolution res = r.resolve(f2);
  EXPECT_EQ(res.unresolved, 2u);
  EXPECT_TRUE(res.missing);
  EXPECT_EQ(res.ack_tick, 3u);
  TypeInfo type;
  type.bind_local = m.bind;
  type.parents.assign(m.bind.size(), -1);
  std::vector<Transform> local(m.bind.size());
  EXPECT_EQ(decode_local(type, f2.characters(0), local), DecodeStatus::kNeedsBaseline);
  // A key decodes without any history.
  EXPECT_EQ(decode_local(type, m.keys[2].characters(0), local), DecodeStatus::kOk);
}

TEST(DeltaResolver, AWarmResolverAllocatesNothing) {
  const Made m = make_frames(120, 8);
  DeltaResolver r;
  guff::v1::Frame f;  // reused, as the Subscription reuses its Read target
  size_t allocations = 0;
  for (size_t i = 0; i < m.frames.size(); ++i) {
    f.CopyFrom(m.frames[i]);  // (the copy may allocate; only resolve() is counted)
    test::AllocationCounter counter;
    const DeltaResolution res = r.resolve(f);
    if (i == 0) {
      EXPECT_GT(counter.count(), 0u) << "control: the counter sees the history's first allocations";
    }
    if (i >= 40) allocations += counter.count();
    ASSERT_EQ(res.unresolved, 0u);
  }
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace guff::client
