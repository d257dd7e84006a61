// The clips payload (guff/wire/anim_clips_codec.h; docs/wire-format.md "Clips payload"): the golden
// vector both ways, round trips that sample bit for bit like the originals (the tiny type, the
// sample soldier, Bob), and hostile payloads.
//
// Regenerate (only on purpose): GUFF_WRITE_STATE_VECTORS=1 build/release/bin/guff_tests
// --gtest_filter='AnimClips.Golden'
#include "guff/wire/anim_clips_codec.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "guff/base/json.h"
#include "guff/base/json_reader.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/model.h"
#include "support/test_support.h"
#include "wire/anim_state_tiny.h"
#include "world/soldier.h"

namespace guff::net {
namespace {

std::string to_hex(std::string_view bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (char c : bytes) {
    out.push_back(digits[static_cast<uint8_t>(c) >> 4]);
    out.push_back(digits[static_cast<uint8_t>(c) & 15]);
  }
  return out;
}
std::string from_hex(std::string_view hex) {
  std::string out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2)
    out.push_back(static_cast<char>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  return out;
}

// Every sequence sampled at every playback frame and between them, and the sequences' plans:
// the decoded type must give the same bits.
void expect_samples_identically(const world::CharacterType& a, const world::CharacterType& b) {
  ASSERT_EQ(a.sequences().size(), b.sequences().size());
  EXPECT_EQ(a.fps_ref(), b.fps_ref());
  EXPECT_EQ(a.name(), b.name());
  const size_t n = size_t(a.num_joints());
  std::vector<Transform> pa(n), pb(n);
  size_t samples = 0;
  for (size_t i = 0; i < a.sequences().size(); ++i) {
    const playback::Sequence &s = a.sequences()[i], &t = b.sequences()[i];
    EXPECT_EQ(s.name(), t.name());
    EXPECT_EQ(s.cycles(), t.cycles());
    EXPECT_EQ(s.root_motion(), t.root_motion());
    ASSERT_EQ(s.length(), t.length());
    for (int64_t f = 0; f <= s.length(); ++f)
      for (double within : {0.0, 0.25, 0.5, 0.9375}) {
        const double p = double(f) + within;
        ASSERT_EQ(s.keyframe_position(p), t.keyframe_position(p));
        ASSERT_TRUE((SampleJob{&s.clip(), s.keyframe_position(p), pa}.run()));
        ASSERT_TRUE((SampleJob{&t.clip(), t.keyframe_position(p), pb}.run()));
        ASSERT_EQ(std::memcmp(pa.data(), pb.data(), n * sizeof(Transform)), 0) << s.name() << " at " << p;
        const Aabb ba = s.bounds(p), bb = t.bounds(p);
        ASSERT_EQ(std::memcmp(&ba, &bb, sizeof(Aabb)), 0) << s.name() << " bounds at " << p;
        ++samples;
      }
  }
  EXPECT_GT(samples, 0u);
}

TEST(AnimClips, Golden) {
  const auto type = test::tiny_type();
  auto payload = encode_type_clips(*type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  const std::string path = std::string(GUFF_SOURCE_DIR) + "/tests/data/wire/state/clips_tiny.json";
  if (std::getenv("GUFF_WRITE_STATE_VECTORS") != nullptr) {
    std::string text;
    JsonWriter w(text);
    w.begin_object()
        .field("format", "guff.clips-vector.v1")
        .field("name", "clips_tiny")
        .field("note",
               "the tiny type of the state vectors: joints root, tip (parent 0); clips sway (3 frames, "
               "root tx and tip qz animated) and hold (2 frames, nothing animated); sequences sway "
               "(counts 1 2, cycles, root motion), hold (3), sway_once (0 0, the same clip); fps_ref 60")
        .field("content_hash", to_hex(payload->substr(payload->size() - 8)))
        .field("payload_hex", to_hex(*payload))
        .end_object();
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path) << text << "\n";
  }
  auto json = read_json(test::read_file(path), "clips_tiny.json");
  ASSERT_TRUE(json.ok()) << json.error().to_string();
  const std::string want = from_hex(json->find("payload_hex")->value.text);
  EXPECT_EQ(to_hex(*payload), to_hex(want));
  EXPECT_EQ(to_hex(want.substr(want.size() - 8)), json->find("content_hash")->value.text);
  EXPECT_EQ(type_clips_hash(want), stored_type_clips_hash(want));
  auto decoded = decode_type_clips(want, test::tiny_skeleton());
  ASSERT_TRUE(decoded.ok()) << decoded.error().to_string();
  expect_samples_identically(*type, **decoded);
  // sway is one clip for two sequences: stored once, shared again after decoding.
  EXPECT_EQ(&(*decoded)->sequences()[0].clip(), &(*decoded)->sequences()[2].clip());
  auto again = encode_type_clips(**decoded);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, want);
}

TEST(AnimClips, SoldierRoundTrip) {
  const auto type = test::soldier_type();
  auto payload = encode_type_clips(*type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  auto decoded = decode_type_clips(*payload, type->model().skeleton);
  ASSERT_TRUE(decoded.ok()) << decoded.error().to_string();
  expect_samples_identically(*type, **decoded);
  size_t keys = 0;
  for (const auto& s : type->sequences()) keys += size_t(s.clip().num_frames());
  std::printf("[ clips    ] soldier: %zu sequences, %zu keyframes, %d joints: payload %zu bytes (float keys: %zu)\n",
              type->sequences().size(), keys, type->num_joints(), payload->size(),
              keys * size_t(type->num_joints()) * 28);
  // The md5anim-like layout stores only animated components: well under the float keys' size.
  EXPECT_LT(payload->size(), keys * size_t(type->num_joints()) * 28 / 2);
}

TEST(AnimClips, BobRoundTrip) {
  GUFF_REQUIRE_MD5_DATA();
  auto model = load_model(test::md5_data_dir() + "/Bob.md5mesh");
  ASSERT_TRUE(model.ok()) << model.error().to_string();
  auto clip = load_clip(test::md5_data_dir() + "/Bob.md5anim", *model->skeleton, "bob");
  ASSERT_TRUE(clip.ok()) << clip.error().to_string();
  world::CharacterTypeSpec spec;
  spec.name = "bob";
  spec.model = *model;
  std::vector<int> counts(size_t((*clip)->num_frames() - 1), 1);
  spec.sequences = {{"walk", *clip, counts, true, false}, {"once", *clip, {}, false, true}};
  auto type = world::CharacterType::build(spec);
  ASSERT_TRUE(type.ok()) << type.error().to_string();
  auto payload = encode_type_clips(**type);
  ASSERT_TRUE(payload.ok()) << payload.error().to_string();
  auto decoded = decode_type_clips(*payload, model->skeleton);
  ASSERT_TRUE(decoded.ok()) << decoded.error().to_string();
  expect_samples_identically(**type, **decoded);
  std::printf("[ clips    ] Bob: %d frames, %d joints: payload %zu bytes\n", (*clip)->num_frames(),
              model->skeleton->num_joints(), payload->size());
}

TEST(AnimClips, HostilePayloadsAreRefused) {
  const auto type = test::tiny_type();
  const std::string good = *encode_type_clips(*type);
  const auto skeleton = test::tiny_skeleton();
  // Every strict prefix.
  for (size_t n = 0; n < good.size(); ++n) EXPECT_FALSE(decode_type_clips(good.substr(0, n), skeleton).ok()) << n;
  // Any changed byte breaks the hash.
  for (size_t i = 0; i < good.size(); ++i) {
    std::string b = good;
    b[i] ^= 0x10;
    EXPECT_FALSE(decode_type_clips(b, skeleton).ok()) << i;
  }
  // Changed bytes with a recomputed hash: refused with a message, or a type that re-encodes to them.
  std::mt19937 rng(7);
  size_t refused = 0;
  for (int k = 0; k < 3000; ++k) {
    std::string b = good;
    b[5 + rng() % (b.size() - 13)] ^= static_cast<char>(1u << (rng() % 8));
    const uint64_t h = type_clips_hash(b);
    for (int i = 0; i < 8; ++i) b[b.size() - 8 + size_t(i)] = static_cast<char>(h >> (8 * i));
    auto t = decode_type_clips(b, skeleton);
    if (!t.ok()) {
      EXPECT_NE(t.error().message.find("byte"), std::string::npos) << t.error().message;
      ++refused;
      continue;
    }
    // Accepted (a changed value): the bytes are canonical.
    auto again = encode_type_clips(**t);
    if (again.ok()) {
      EXPECT_EQ(to_hex(*again), to_hex(b));
    }
  }
  EXPECT_GT(refused, 300u);
  // The wrong skeleton.
  auto other = decode_type_clips(good, test::soldier_type()->model().skeleton);
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("joints but the skeleton has"), std::string::npos) << other.error().message;
  EXPECT_FALSE(decode_type_clips(good, nullptr).ok());
}

}  // namespace
}  // namespace guff::net
