// Replicated animation state end to end, without the network: over the scripted demo minute
// (tests/world/anim_state_demo.h: every state and transition of the sample soldier) a "server"
// samples the 60 Hz World at 30 fps as the publisher does, encodes each character's state
// (absolute, and delta against an acknowledged baseline), a "client" decodes it against the
// baseline it holds and samples it with the type rebuilt from the clips payload; the pose must be
// the server's POSE_LOCAL_F32 payload bit for bit at every sampled tick. Also Bob
// (../shared/data/md5) with blends and interruptions of its own. Reports the bytes.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <optional>

#include "guff/playback/timing.h"
#include "guff/rig/model.h"
#include "guff/wire/anim_clips_codec.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/pose_codec.h"
#include "support/test_support.h"
#include "world/anim_state_demo.h"
#include "world/soldier.h"

namespace guff::net {
namespace {

using world::AnimState;

constexpr double kFps = 30.0;
constexpr uint64_t kTicksPerFrame = 2;  // 30 fps on a 60 Hz world

// The publisher's rule (server/publisher.cpp sees_own_pose): the tick's own pose when the observer
// is at least as fast as fps_ref or its grid falls on the clock, else sample_observed.
bool sees_own_pose(const world::CharacterView& v, double fps) {
  const playback::ObserverClock observer(fps, v.type->fps_ref());
  return observer.factor() >= 1.0 || v.clock - observer.quantise(v.clock) < 1e-6;
}

// What the server holds per character for one client: the states it sent, by tick, until acknowledged.
struct Sent {
  AnimState state;
  std::vector<Transform> pose;  // a raw frozen pose's storage
};

// One client of the server: receives the states of every character, acknowledges them late and
// loses some; the server encodes against the newest acknowledged state it still has.
struct Link {
  const char* name;
  uint32_t loss_every = 0;  // every Nth frame is lost (0: none)
  uint64_t ack_delay = 0;   // frames until the server learns of a received frame
  bool delta = true;

  // Server side, per character: sent states by tick; the newest acknowledged tick.
  std::map<world::CharacterId, std::map<uint64_t, Sent>> sent;
  std::map<world::CharacterId, uint64_t> acked;
  std::deque<std::pair<uint64_t, std::pair<world::CharacterId, uint64_t>>> acks;  // (due frame, (id, tick))
  // Client side: received states by tick.
  std::map<world::CharacterId, std::map<uint64_t, Sent>> received;

  uint64_t bytes = 0, records = 0, deltas = 0, lost = 0, largest = 0;
  uint64_t frame = 0;
};

// Runs `step` (advances the world one tick, false at the end) and every 2 ticks checks every
// character through every link, counting the poses compared in `checked`.
template <typename Step>
void replicate(world::World& w, const world::CharacterType& server_type, const world::CharacterType& client_type,
               std::vector<Link>& links, Step step, const std::vector<world::CharacterId>& ids_ref, uint64_t& checked) {
  const size_t joints = size_t(server_type.num_joints());
  world::ObserveScratch observe;
  world::AnimScratch scratch;
  std::vector<Transform> observed(joints), sampled(joints);
  std::string server_f32, client_f32, record;
  checked = 0;
  while (step()) {
    if (w.tick_count() % kTicksPerFrame != 0) continue;
    const uint64_t tick = w.tick_count();
    for (world::CharacterId id : ids_ref) {
      const world::CharacterView v = w.view(id);
      if (v.type == nullptr) continue;
      // The server's POSE_LOCAL_F32 payload, as the publisher builds it.
      const bool own = sees_own_pose(v, kFps);
      std::span<const Transform> local = v.local;
      if (!own) {
        EXPECT_TRUE(w.sample_observed(id, kFps, observe, observed));
        local = observed;
      }
      server_f32.clear();
      encode_joints_f32(local, server_f32);
      AnimState state;
      EXPECT_TRUE(w.anim_state(id, own ? 0.0 : kFps, state));
      for (Link& link : links) {
        ++link.frame;
        // Acknowledgements that have arrived by now.
        while (!link.acks.empty() && link.acks.front().first <= link.frame) {
          const auto [ack_id, ack_tick] = link.acks.front().second;
          link.acks.pop_front();
          uint64_t& a = link.acked[ack_id];
          a = std::max(a, ack_tick);
        }
        auto& history = link.sent[id];
        record.clear();
        const auto base = link.acked.count(id) ? history.find(link.acked[id]) : history.end();
        if (link.delta && base != history.end() && tick - base->first <= kMaxDeltaTicks) {
          ASSERT_TRUE(encode_anim_state_delta(client_type.sequences(), state, base->second.state,
                                              uint32_t(tick - base->first), record));
          ++link.deltas;
        } else {
          ASSERT_TRUE(encode_anim_state(client_type.sequences(), state, record));
        }
        Sent& kept = history[tick];
        kept.pose.assign(state.frozen_pose.begin(), state.frozen_pose.end());
        kept.state = state;
        if (!state.frozen_pose.empty()) kept.state.frozen_pose = kept.pose;
        // The server forgets what is older than the newest acknowledged state.
        if (link.acked.count(id)) history.erase(history.begin(), history.lower_bound(link.acked[id]));
        link.bytes += record.size();
        link.largest = std::max<uint64_t>(link.largest, record.size());
        ++link.records;
        if (link.loss_every != 0 && link.frame % link.loss_every == 0) {
          ++link.lost;
          continue;
        }
        // The client: the baseline by tick, decode, sample with the rebuilt type.
        AnimStateHeader h;
        ASSERT_TRUE(read_anim_state_header(record, h));
        auto& have = link.received[id];
        const AnimState* baseline = nullptr;
        if (h.delta) {
          const auto b = have.find(tick - h.ticks);
          ASSERT_NE(b, have.end()) << link.name << ": the client lacks the baseline the server used";
          baseline = &b->second.state;
        }
        Sent got;
        got.pose.resize(joints);
        ASSERT_EQ(decode_anim_state(record, client_type.sequences(), baseline, got.state, got.pose), StateDecode::kOk)
            << link.name << " tick " << tick;
        ASSERT_TRUE(world::same_anim_state(got.state, state));
        if (got.state.frozen_pose.empty()) got.pose.clear();
        ASSERT_TRUE(world::sample_local_pose(client_type, got.state, sampled, scratch));
        client_f32.clear();
        encode_joints_f32(sampled, client_f32);
        ASSERT_EQ(client_f32.size(), server_f32.size());
        ASSERT_EQ(std::memcmp(client_f32.data(), server_f32.data(), server_f32.size()), 0)
            << link.name << ": pose differs at tick " << tick << " character " << id;
        have[tick] = std::move(got);
        if (!have.empty() && have.begin()->first + 400 < tick) have.erase(have.begin());
        link.acks.push_back({link.frame + link.ack_delay * ids_ref.size(), {id, tick}});
        ++checked;
      }
    }
  }
}

void report(const char* what, const std::vector<Link>& links) {
  for (const Link& l : links)
    std::printf(
        "[ state    ] %s, %s: %llu records, %.2f bytes per character-frame (largest %llu), %llu deltas, "
        "%llu lost\n",
        what, l.name, static_cast<unsigned long long>(l.records), l.records ? double(l.bytes) / double(l.records) : 0.0,
        static_cast<unsigned long long>(l.largest), static_cast<unsigned long long>(l.deltas),
        static_cast<unsigned long long>(l.lost));
}

std::vector<Link> standard_links() {
  std::vector<Link> links(3);
  links[0].name = "absolute";
  links[0].delta = false;
  links[1].name = "delta, every frame acknowledged at once";
  links[2].name = "delta, 1 frame in 10 lost, acknowledgements 3 frames late";
  links[2].loss_every = 10;
  links[2].ack_delay = 3;
  return links;
}

TEST(AnimStateReplication, DemoMinuteSamplesTheServersPoseExactly) {
  test::DemoMinute demo;
  const auto type = test::soldier_type();
  auto payload = encode_type_clips(*type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  auto client_type = decode_type_clips(*payload, type->model().skeleton);
  ASSERT_TRUE(client_type.ok()) << client_type.error().to_string();
  std::vector<Link> links = standard_links();
  uint64_t checked = 0;
  replicate(
      demo.w, *type, **client_type, links, [&] { return demo.step(); }, demo.ids, checked);
  // The minute went through everything the soldier does.
  for (const auto& st : type->fsm().states()) EXPECT_TRUE(demo.states.count(st.name)) << st.name;
  for (const auto& t : test::DemoMinute::configured())
    EXPECT_TRUE(demo.changes.count(t)) << "transition " << t.first << " -> " << t.second << " never happened";
  EXPECT_GE(demo.deepest_freeze, 2);
  EXPECT_GT(checked, 3u * 6u * 1700u);
  report("soldier demo minute", links);
  std::printf("[ state    ] soldier clips payload: %zu bytes\n", payload->size());
  // The target: <= 24 bytes per character-frame with delta, on a perfect link and a lossy one.
  EXPECT_LE(double(links[1].bytes) / double(links[1].records), 24.0);
  EXPECT_LE(double(links[2].bytes) / double(links[2].records), 24.0);
  EXPECT_GT(links[2].lost, 0u);
  EXPECT_GT(links[2].deltas, links[2].records / 2);
}

TEST(AnimStateReplication, BobSamplesTheServersPoseExactly) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(test::md5_data_dir() + "/Bob.md5mesh");
  ASSERT_TRUE(model.ok()) << model.error().to_string();
  auto clip = load_clip(test::md5_data_dir() + "/Bob.md5anim", *model->skeleton, "bob");
  ASSERT_TRUE(clip.ok()) << clip.error().to_string();
  // Bob's one clip as two sequences (a slow looping one with two intermediate frames per segment,
  // a once-through one at the clip's rate) and events that blend between them, also mid-blend.
  world::CharacterTypeSpec spec;
  spec.name = "bob";
  spec.model = *model;
  const size_t segments = size_t((*clip)->num_frames() - 1);
  spec.sequences = {{"loop", *clip, std::vector<int>(segments, 2), true, false},
                    {"once", *clip, std::vector<int>(segments, 1), false, true}};
  spec.fsm.states = {{"looping", {"loop"}}, {"playing", {"once"}}};
  playback::BlendParams slow{.blend_frames = 12, .current_cycles = true, .following_cycles = false};
  playback::BlendParams quick{.blend_frames = 5, .current_cycles = false, .following_cycles = true};
  spec.fsm.transitions = {{"looping", "", "once", "playing", "go", false, 0, slow},
                          {"playing", "", "loop", "looping", "back", false, 0, quick},
                          {"playing", "", "loop", "looping", "done", true, 40, slow}};
  spec.fsm.settings.fps_ref = 60.0;
  auto type = world::CharacterType::build(spec);
  ASSERT_TRUE(type.ok()) << type.error().to_string();
  world::World w;
  ASSERT_TRUE(w.add_type(*type).ok());
  std::vector<world::CharacterId> ids;
  auto payload = encode_type_clips(**type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  auto client_type = decode_type_clips(*payload, model->skeleton);
  ASSERT_TRUE(client_type.ok()) << client_type.error().to_string();
  std::vector<Link> links = standard_links();
  size_t frozen = 0;
  const auto step = [&] {
    const uint64_t t = w.tick_count();
    if (t >= 1800) return false;
    if (t < 4 && t % 2 == 1) ids.push_back(*w.spawn("bob"));  // odd ticks: observers sample a frame back
    for (size_t i = 0; i < ids.size(); ++i) {
      const uint64_t k = t + 13 * i;
      if (k % 97 == 0) w.send_event(ids[i], "go");
      if (k % 97 == 4) w.send_event(ids[i], "back");  // inside the blend "go" started: an interruption
      if (k % 211 == 0) w.force_state(ids[i], "looping");
    }
    w.tick(test::DemoMinute::kTick);
    for (world::CharacterId id : ids) {
      AnimState s;
      frozen += w.anim_state(id, 0.0, s) && s.core.frozen;
    }
    return true;
  };
  uint64_t checked = 0;
  replicate(w, **type, **client_type, links, step, ids, checked);
  EXPECT_GT(checked, 3u * 2u * 800u);
  EXPECT_GT(frozen, 10u);
  report("Bob, 30 s", links);
  std::printf("[ state    ] Bob clips payload: %zu bytes\n", payload->size());
  EXPECT_LE(double(links[1].bytes) / double(links[1].records), 24.0);
}

}  // namespace
}  // namespace guff::net
