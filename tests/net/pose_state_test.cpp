// POSE_STATE against the real guffd (docs/wire-format.md "POSE_STATE", "Clips payload"): the SDK
// fetches the soldier's clips with GetTypeAssets (clips = true), streams POSE_STATE beside
// POSE_LOCAL_F32 at the same rates, and the poses it samples locally (client::LocalSampler) are
// the streamed POSE_LOCAL_F32 joints bit for bit, frame by frame, character by character. The
// exhaustive check (every FSM state and transition of a scripted minute, deltas, loss) runs the
// World in process: tests/wire/anim_state_demo_test.cpp, tests/client/sample_locally_test.cpp.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>

#include "guff/client/assets.h"
#include "guff/client/sample_locally.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"
#include "guff/wire/anim_clips_codec.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/content_hash.h"
#include "guff/wire/pose_codec.h"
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

grpc::Status get_assets(const Guffd& server, bool clips, guff::v1::TypeAssets* reply,
                        const uint64_t* if_hash = nullptr) {
  guff::v1::GetTypeAssetsRequest req;
  req.set_type("soldier");
  req.set_clips(clips);
  if (if_hash != nullptr) req.set_if_hash(*if_hash);
  return server.stub()->GetTypeAssets(context(30).get(), req, reply);
}

TEST(PoseState, GetTypeAssetsDeliversTheClipsUnderTheirOwnContentHash) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  guff::v1::TypeAssets plain, with;
  ASSERT_TRUE(get_assets(server, false, &plain).ok());
  ASSERT_TRUE(get_assets(server, true, &with).ok());
  EXPECT_TRUE(plain.clips().empty());  // a client that does not ask gets the reply it always got
  ASSERT_FALSE(with.clips().empty());
  std::printf("[ state    ] soldier: assets %zu bytes, with clips %zu bytes (clips payload %zu)\n",
              plain.ByteSizeLong(), with.ByteSizeLong(), with.clips().size());
  // The hash covers the clips (row 8): a reply with clips is a different reply.
  EXPECT_EQ(with.content_hash(), wire::type_assets_hash(with));
  EXPECT_NE(with.content_hash(), plain.content_hash());
  guff::v1::TypeAssets stripped = with;
  stripped.clear_clips();
  stripped.clear_content_hash();
  EXPECT_EQ(wire::type_assets_hash(stripped), plain.content_hash());
  // The payload carries its own FNV-1a 64 and is the server's encoding of the soldier.
  EXPECT_EQ(net::stored_type_clips_hash(with.clips()), net::type_clips_hash(with.clips()));
  // if_hash revalidates the reply that was asked for.
  guff::v1::TypeAssets again;
  const uint64_t h = with.content_hash();
  ASSERT_TRUE(get_assets(server, true, &again, &h).ok());
  EXPECT_TRUE(again.unchanged());
  EXPECT_TRUE(again.clips().empty());
  ASSERT_TRUE(get_assets(server, false, &again, &h).ok());  // the hash of the reply with clips is stale here
  EXPECT_FALSE(again.unchanged());
  EXPECT_EQ(again.content_hash(), plain.content_hash());
  // The SDK: fetched with clips, decoded, and the clips decode into a type.
  auto assets = client::fetch_type_assets(connect_to(server), "soldier", true);
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();
  EXPECT_EQ(assets->clips, with.clips());
  EXPECT_EQ(assets->content_hash, with.content_hash());
}

TEST(PoseState, LocallySampledPosesAreTheStreamedLocalF32PosesBitForBit) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  for (const char* state : {"patrol", "attack", "flee", "death", "alert"}) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.set_state(state);
    guff::v1::SpawnReply reply;
    ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok()) << state;
  }
  guff::v1::ListTypesReply list;
  ASSERT_TRUE(stub->ListTypes(context().get(), guff::v1::ListTypesRequest(), &list).ok());
  auto table = client::TypeTable::build(list);
  ASSERT_TRUE(table.ok()) << table.error().to_string();
  const client::TypeInfo* soldier = table->find("soldier");
  ASSERT_NE(soldier, nullptr);
  auto assets = client::fetch_type_assets(connect_to(server), "soldier", true);
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();
  client::LocalSampler sampler;
  auto added = sampler.add_type(*soldier, assets->clips);
  ASSERT_TRUE(added.ok()) << added.error().to_string();

  // Pairs of streams at the same rate, one POSE_LOCAL_F32 and one POSE_STATE: a stream's grid is
  // the world clock's, so both get frames on the same ticks. 20 fps sees an earlier clock than the
  // tick's on some frames (state.back > 0) when fps_ref is above it.
  struct Pair {
    double fps;
    std::map<uint64_t, guff::v1::Frame> frames[2];
  } pairs[2] = {{30.0, {}}, {20.0, {}}};
  std::unique_ptr<grpc::ClientContext> ctx[4];
  std::unique_ptr<grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>> streams[4];
  for (int s = 0; s < 4; ++s) {
    ctx[s] = context(120);
    streams[s] = stub->Stream(ctx[s].get());
    ASSERT_TRUE(
        streams[s]->Write(report(pairs[s / 2].fps, s % 2 == 0 ? guff::v1::POSE_LOCAL_F32 : guff::v1::POSE_STATE)));
  }
  for (int k = 0; k < 90; ++k)  // round robin, so that no stream falls far behind the others
    for (int s = 0; s < 4; ++s) {
      guff::v1::Frame f;
      ASSERT_TRUE(streams[s]->Read(&f)) << "stream " << s << " frame " << k;
      pairs[s / 2].frames[s % 2][f.tick()] = std::move(f);
    }
  for (int s = 0; s < 4; ++s) {
    ctx[s]->TryCancel();
    streams[s]->Finish();
  }

  const size_t nj = soldier->num_joints();
  std::vector<Transform> streamed(nj);
  size_t compared = 0, blended = 0, back = 0, largest = 0, bytes = 0, frame_bytes = 0, local_bytes = 0;
  for (Pair& p : pairs) {
    client::LocalSampler own;  // per stream: its records are absolute, no history is shared
    ASSERT_TRUE(own.add_type(*soldier, assets->clips).ok());
    for (const auto& [tick, lf] : p.frames[0]) {
      const auto sf = p.frames[1].find(tick);
      if (sf == p.frames[1].end()) continue;
      ASSERT_EQ(sf->second.characters_size(), lf.characters_size()) << "tick " << tick;
      for (const guff::v1::CharacterFrame& lc : lf.characters()) {
        const guff::v1::CharacterFrame* sc = nullptr;
        for (const auto& c : sf->second.characters())
          if (c.id() == lc.id()) sc = &c;
        ASSERT_NE(sc, nullptr) << "tick " << tick << " id " << lc.id();
        ASSERT_EQ(sc->format(), guff::v1::POSE_STATE);
        ASSERT_EQ(sc->clock(), lc.clock());
        net::AnimStateHeader h;
        ASSERT_TRUE(net::read_anim_state_header(sc->pose(), h));
        EXPECT_FALSE(h.delta);  // these raw streams never acknowledge: absolute records
        ASSERT_EQ(own.receive(sc->type_index(), sc->id(), tick, sc->pose()), net::StateDecode::kOk)
            << p.fps << " fps, tick " << tick << " id " << sc->id();
        ASSERT_TRUE(net::decode_joints_f32(lc.pose(), streamed));
        const auto local = own.local();
        ASSERT_EQ(local.size(), nj);
        // Bit for bit: the bytes POSE_LOCAL_F32 would carry for the local pose are the streamed bytes.
        std::string mine;
        net::encode_joints_f32(local, mine);
        ASSERT_EQ(mine.size(), lc.pose().size());
        ASSERT_EQ(std::memcmp(mine.data(), lc.pose().data(), mine.size()), 0)
            << p.fps << " fps, tick " << tick << " id " << lc.id() << ": the locally sampled pose differs";
        ++compared;
        blended += own.state()->core.blending;
        back += own.state()->back > 0.0;
        largest = std::max(largest, sc->pose().size());
        bytes += sc->pose().size();
        frame_bytes += sc->ByteSizeLong();
        local_bytes += lc.ByteSizeLong();
      }
    }
  }
  std::printf(
      "[ state    ] guffd: %zu character-frames compared bit for bit (%zu blending, %zu sampled back), "
      "%.2f bytes of state per character-frame (largest %zu); CharacterFrame with its header fields: %.2f bytes "
      "(POSE_LOCAL_F32: %.2f)\n",
      compared, blended, back, compared ? double(bytes) / double(compared) : 0.0, largest,
      compared ? double(frame_bytes) / double(compared) : 0.0, compared ? double(local_bytes) / double(compared) : 0.0);
  // At least half of each pair's 90 frames meet on a tick, five characters each. (Whether the 20 fps
  // grid falls between a character's clocks depends on the tick it was spawned at: printed, not
  // asserted; the in-process tests cover back > 0 deterministically.)
  EXPECT_GE(compared, 2u * 45u * 5u);
}

// The SDK end to end with acknowledgements: a POSE_STATE Subscription in poll mode acknowledges the
// frames it gives out, so guffd sends deltas against them; the LocalSampler fed every frame decodes
// each one and samples exactly the POSE_LOCAL_F32 pose of the same tick.
TEST(PoseState, ASubscriptionAcknowledgesAndGetsDeltasThatSampleExactly) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  for (const char* state : {"patrol", "attack", "flee", "death", "alert"}) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.set_state(state);
    guff::v1::SpawnReply reply;
    ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok()) << state;
  }
  guff::v1::ListTypesReply list;
  ASSERT_TRUE(stub->ListTypes(context().get(), guff::v1::ListTypesRequest(), &list).ok());
  auto table = client::TypeTable::build(list);
  ASSERT_TRUE(table.ok());
  const client::TypeInfo* soldier = table->find("soldier");
  ASSERT_NE(soldier, nullptr);
  const client::Connection conn = connect_to(server);
  auto assets = client::fetch_type_assets(conn, "soldier", true);
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();
  client::LocalSampler sampler;
  ASSERT_TRUE(sampler.add_type(*soldier, assets->clips).ok());
  client::SubscribeOptions so;
  so.fps = 30.0;
  so.queue_frames = 512;  // nothing dropped locally: every frame reaches the sampler
  so.format = guff::v1::POSE_STATE;
  auto state_sub = client::Subscription::start(conn, so);
  so.format = guff::v1::POSE_LOCAL_F32;
  auto local_sub = client::Subscription::start(conn, so);
  ASSERT_TRUE(state_sub.ok() && local_sub.ok());
  std::map<uint64_t, guff::v1::Frame> local_frames;
  size_t decoded = 0, deltas = 0, delta_bytes = 0, compared = 0;
  guff::v1::Frame f;
  std::vector<Transform> streamed(soldier->num_joints());
  std::map<uint64_t, std::map<uint32_t, std::vector<Transform>>> sampled;
  while (decoded < 5u * 90u) {
    ASSERT_TRUE((*state_sub)->wait_for(f, std::chrono::seconds(30))) << "after " << decoded;
    for (const auto& c : f.characters()) {
      net::AnimStateHeader h;
      ASSERT_TRUE(net::read_anim_state_header(c.pose(), h));
      if (h.delta) {
        ++deltas;
        delta_bytes += c.pose().size();
      }
      ASSERT_EQ(sampler.receive(c.type_index(), c.id(), f.tick(), c.pose()), net::StateDecode::kOk)
          << "tick " << f.tick() << " id " << c.id();
      const auto l = sampler.local();
      sampled[f.tick()][c.id()].assign(l.begin(), l.end());
      ++decoded;
    }
  }
  (*state_sub)->stop();
  while ((*local_sub)->poll(f)) local_frames[f.tick()] = f;
  (*local_sub)->stop();
  for (const auto& [tick, lf] : local_frames) {
    const auto it = sampled.find(tick);
    if (it == sampled.end()) continue;
    for (const auto& lc : lf.characters()) {
      const auto s = it->second.find(lc.id());
      if (s == it->second.end()) continue;
      ASSERT_TRUE(net::decode_joints_f32(lc.pose(), streamed));
      std::string mine, theirs;
      net::encode_joints_f32(s->second, mine);
      ASSERT_EQ(mine, lc.pose()) << "tick " << tick << " id " << lc.id() << ": the sampled pose differs";
      ++compared;
    }
  }
  std::printf(
      "[ state    ] Subscription: %zu records decoded, %zu deltas (%.2f bytes each), %zu compared bit for bit\n",
      decoded, deltas, deltas ? double(delta_bytes) / double(deltas) : 0.0, compared);
  EXPECT_GT(deltas, decoded / 2) << "acknowledged frames become baselines";
  EXPECT_GT(compared, 100u);
}

}  // namespace
}  // namespace guff::test
