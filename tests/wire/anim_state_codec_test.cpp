// The animation state record (guff/wire/anim_state_codec.h; docs/wire-format.md "Animation
// state"): the golden vectors in tests/data/wire/state/ both ways (the encoder must produce exactly
// the committed bytes; the decoder must give exactly the committed state, or the committed
// refusal), round trips, the delta rule, and hostile bytes.
//
// Regenerate (only on purpose, after a deliberate change of the encoding; review the diff):
//   GUFF_WRITE_STATE_VECTORS=1 build/release/bin/guff_tests --gtest_filter='AnimStateGolden.*'
#include "guff/wire/anim_state_codec.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>

#include "guff/base/json.h"
#include "guff/base/json_reader.h"
#include "support/test_support.h"
#include "wire/anim_state_tiny.h"

namespace guff::net {
namespace {

using world::AnimCore;
using world::AnimState;

std::string state_dir() { return std::string(GUFF_SOURCE_DIR) + "/tests/data/wire/state"; }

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

// ---- states as JSON ------------------------------------------------------------------------------

void write_player(JsonWriter& w, const world::AnimPlayerState& p) {
  w.begin_object().field("sequence", p.sequence).field("frame", p.frame).field("ended", p.ended).end_object();
}
void write_core(JsonWriter& w, const AnimCore& c) {
  w.begin_object();
  w.key("current");
  write_player(w, c.current);
  w.field("blending", c.blending);
  if (c.blending) {
    w.key("following");
    write_player(w, c.following);
    w.field("frozen", c.frozen).field("current_cycles", c.current_cycles).field("following_cycles", c.following_cycles);
    w.field("vertex_blend", c.vertex_blend).field("blend_frames", c.blend_frames).field("elapsed", c.elapsed);
    w.field("offset", c.offset);
  }
  w.end_object();
}
void write_state(JsonWriter& w, const AnimState& s) {
  w.begin_object();
  w.key("core");
  write_core(w, s.core);
  w.field("back", s.back).field("step", s.step);
  if (s.core.frozen && s.freeze_depth > 0) {
    w.key("freeze").begin_array();
    for (int i = 0; i < s.freeze_depth; ++i) write_core(w, s.freeze[i]);
    w.end_array();
  }
  if (!s.frozen_pose.empty()) {
    w.key("frozen_pose").begin_array();
    for (const Transform& t : s.frozen_pose) {
      w.begin_array();
      for (float v :
           {t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w})
        w.value(v);
      w.end_array();
    }
    w.end_array();
  }
  w.end_object();
}

const JsonValue& member(const JsonValue& v, std::string_view key) {
  static const JsonValue none;
  const JsonMember* m = v.find(key);
  return m ? m->value : none;
}
world::AnimPlayerState read_player(const JsonValue& v) {
  world::AnimPlayerState p;
  p.sequence = static_cast<int32_t>(member(v, "sequence").number);
  p.frame = member(v, "frame").number;
  p.ended = member(v, "ended").boolean;
  return p;
}
Vec3 read_vec3(const JsonValue& v) {
  if (v.items.size() != 3) return Vec3(0.0f);
  return Vec3(float(v.items[0].number), float(v.items[1].number), float(v.items[2].number));
}
AnimCore read_core(const JsonValue& v) {
  AnimCore c;
  c.current = read_player(member(v, "current"));
  c.blending = member(v, "blending").boolean;
  if (c.blending) {
    c.following = read_player(member(v, "following"));
    c.frozen = member(v, "frozen").boolean;
    c.current_cycles = member(v, "current_cycles").boolean;
    c.following_cycles = member(v, "following_cycles").boolean;
    c.vertex_blend = member(v, "vertex_blend").boolean;
    c.blend_frames = static_cast<int32_t>(member(v, "blend_frames").number);
    c.elapsed = member(v, "elapsed").number;
    c.offset = read_vec3(member(v, "offset"));
  }
  return c;
}
AnimState read_state(const JsonValue& v, std::vector<Transform>& pose) {
  AnimState s;
  s.core = read_core(member(v, "core"));
  s.back = member(v, "back").number;
  s.step = member(v, "step").number;
  const JsonValue& freeze = member(v, "freeze");
  s.freeze_depth = static_cast<int32_t>(freeze.items.size());
  for (size_t i = 0; i < freeze.items.size() && i < size_t(world::kMaxFreezeDepth); ++i)
    s.freeze[i] = read_core(freeze.items[i]);
  pose.clear();
  for (const JsonValue& row : member(v, "frozen_pose").items) {
    float f[7] = {};
    for (size_t k = 0; k < 7 && k < row.items.size(); ++k) f[k] = float(row.items[k].number);
    pose.push_back(Transform{Vec3(f[0], f[1], f[2]), Quat(f[6], f[3], f[4], f[5])});
  }
  if (!pose.empty()) s.frozen_pose = pose;
  return s;
}

// ---- the cases -----------------------------------------------------------------------------------

struct Case {
  std::string name;
  std::string note;
  std::optional<AnimState> baseline;  // delta cases (and a delta refused for want of one: none)
  uint32_t ticks = 0;
  std::optional<AnimState> state;                    // valid cases
  std::string payload;                               // generated from state (valid) or hand-made (reject)
  std::string reject;                                // to_string(StateDecode) of a refused payload
  std::vector<Transform> baseline_pose, state_pose;  // storage of raw frozen poses
};

AnimState playing(int32_t seq, double frame, double step = 1.0) {
  AnimState s;
  s.core.current = {seq, frame, false};
  s.step = step;
  return s;
}
AnimState blending(double frame, double following_frame, double elapsed) {
  AnimState s = playing(0, frame);
  AnimCore& c = s.core;
  c.blending = true;
  c.following = {1, following_frame, false};
  c.blend_frames = 6;
  c.elapsed = elapsed;
  c.current_cycles = true;
  c.offset = Vec3(1.5f, -0.25f, 0.0f);
  return s;
}

std::vector<Case> cases() {
  const auto seqs = test::tiny_type()->sequences();
  std::vector<Case> out;
  out.reserve(64);  // the cases point into each other (frozen poses): no reallocation
  const auto valid = [&](std::string name, std::string note, AnimState s) {
    Case c;
    c.name = std::move(name);
    c.note = std::move(note);
    c.state = s;
    out.push_back(std::move(c));
    return &out.back();
  };
  const auto delta = [&](std::string name, std::string note, AnimState base, uint32_t ticks, AnimState s) {
    Case* c = valid(std::move(name), std::move(note), s);
    c->baseline = base;
    c->ticks = ticks;
    return c;
  };
  const auto refuse = [&](std::string name, std::string note, std::string hex, StateDecode why) {
    Case c;
    c.name = std::move(name);
    c.note = std::move(note);
    c.payload = from_hex(hex);
    c.reject = to_string(why);
    out.push_back(std::move(c));
    return &out.back();
  };

  valid("absolute_playing", "sequence 0 at playback frame 3.25, one frame per tick", playing(0, 3.25));
  AnimState held = playing(1, 4.0);
  held.core.current.ended = true;
  held.back = 1.0;
  valid("absolute_held", "sequence 1 played once, held at its end; sampled one frame back", held);
  valid("absolute_blending", "a blend 0.75 of 6 frames in, positioning offset, the current may cycle",
        blending(2.5, 0.75, 0.75));
  AnimState chain = blending(1.0, 1.5, 1.5);
  chain.core.frozen = true;
  chain.core.current = chain.core.following;  // what the World keeps as the frozen blend's current
  chain.core.current_cycles = false;
  chain.freeze_depth = 2;
  chain.freeze[0] = blending(2.0, 0.5, 0.5).core;
  chain.freeze[0].frozen = true;
  chain.freeze[0].following.sequence = 2;
  chain.freeze[1] = playing(0, 4.5).core;
  valid("absolute_frozen_chain", "an interrupted blend whose frozen side is an interrupted blend of a still pose",
        chain);
  AnimState raw = blending(1.0, 1.5, 1.5);
  raw.core.frozen = true;
  Case* raw_case = valid("absolute_frozen_pose", "an interrupted blend whose frozen side travels as its pose", raw);
  raw_case->state_pose = {Transform{Vec3(0.5f, 0.0f, 0.0f), Quat(-1.0f, 0.0f, 0.0f, 0.0f)},
                          Transform{Vec3(10.0f, 0.0f, 0.0f), Quat(-0.96824584f, 0.0f, 0.0f, 0.25f)}};
  raw_case->state->frozen_pose = raw_case->state_pose;

  const AnimState base = blending(2.5, 0.75, 0.75);
  delta("delta_clocks_only", "two ticks on, only the clocks moved: kind, ticks, an empty mask", base, 2,
        world::advance_anim_state(seqs, base, 2));
  delta("delta_blend_ends", "eight ticks on, the blend has ended on its own (predicted)", base, 8,
        world::advance_anim_state(seqs, base, 8));
  AnimState begun = blending(4.0, 0.5, 0.5);
  begun.core.current_cycles = false;
  begun.core.offset = Vec3(0.0f);
  delta("delta_transition", "a blend starts: flags, following, B, elapsed", playing(0, 2.0), 2, begun);
  AnimState moved_back = world::advance_anim_state(seqs, base, 2);
  moved_back.back = 1.0;
  delta("delta_back", "the observer's offset changed, nothing else", base, 2, moved_back);
  AnimState frozen_now = blending(1.0, 0.5, 0.5);
  frozen_now.core.frozen = true;
  frozen_now.core.current = {1, 2.25, false};
  frozen_now.core.current_cycles = false;
  frozen_now.freeze_depth = 1;
  frozen_now.freeze[0] = world::advance_anim_state(seqs, base, 1).core;
  delta("delta_interrupted", "a blend interrupted: the frozen side is the last tick's state", base, 2, frozen_now);
  delta("delta_chain_kept", "a frozen blend two ticks on: the chain is the baseline's", chain, 2,
        world::advance_anim_state(seqs, chain, 2));
  Case* kept = delta("delta_pose_kept", "a frozen blend two ticks on: the decoder keeps the baseline's pose",
                     *raw_case->state, 2, AnimState{});
  kept->baseline_pose = raw_case->state_pose;
  kept->baseline->frozen_pose = kept->baseline_pose;
  kept->state = world::advance_anim_state(seqs, *kept->baseline, 2);

  // Refusals (hand-made bytes; the decoder must say exactly this).
  refuse("reject_kind", "kind 3 does not exist", "0300", StateDecode::kMalformed);
  refuse("reject_truncated_frame", "the current frame has 7 of its 8 bytes", "010600000000000000",
         StateDecode::kMalformed);
  refuse("reject_trailing_byte", "a byte after the last field", "01020000", StateDecode::kMalformed);
  refuse("reject_unknown_field", "mask bit 11", "01801000", StateDecode::kMalformed);
  refuse("reject_overlong_varint", "the mask in two bytes where one does", "018000", StateDecode::kMalformed);
  refuse("reject_flag_bit7", "flags bit 7 is reserved", "010380", StateDecode::kMalformed);
  refuse("reject_blend_flag_without_blend", "the frozen flag on a state that is not blending", "010104",
         StateDecode::kMalformed);
  refuse("reject_following_without_blend", "a following sequence on a state that is not blending", "01080001",
         StateDecode::kMalformed);
  refuse("reject_freeze_without_frozen", "a frozen side on a blend that is not frozen", "01810802",
         StateDecode::kMalformed);
  refuse("reject_unchanged_field", "a delta whose current frame equals the prediction (3.0)", "0202040000000000000840",
         StateDecode::kMalformed)
      ->baseline = playing(0, 1.0);
  refuse("reject_sequence_out_of_range", "sequence 3 of a type with 3", "010203", StateDecode::kInvalid);
  refuse("reject_nan_frame", "a NaN playback frame", "010600000000000000f87f", StateDecode::kInvalid);
  refuse("reject_negative_step", "a negative step", "01820400000000000000f0bf", StateDecode::kInvalid);
  refuse("reject_delta_without_baseline", "a delta and no baseline", "020200", StateDecode::kNoBaseline);
  refuse("reject_too_many_ticks", "a delta 4097 ticks after its baseline", "02812000", StateDecode::kMalformed)
      ->baseline = playing(0, 3.0);
  refuse("reject_freeze_depth", "a chain of 5", "0181080605", StateDecode::kMalformed);
  // absolute_frozen_pose with the last float of its pose (joint 1's qw) a NaN.
  std::string nan_pose;
  EXPECT_TRUE(encode_anim_state(seqs, *raw_case->state, nan_pose));
  nan_pose.replace(nan_pose.size() - 4, 4, std::string("\x00\x00\xc0\x7f", 4));
  refuse("reject_nan_frozen_pose", "absolute_frozen_pose with joint 1's qw a NaN", to_hex(nan_pose),
         StateDecode::kInvalid);
  return out;
}

std::string encode(const Case& c) {
  const auto seqs = test::tiny_type()->sequences();
  std::string out;
  const bool ok = c.baseline ? encode_anim_state_delta(seqs, *c.state, *c.baseline, c.ticks, out)
                             : encode_anim_state(seqs, *c.state, out);
  EXPECT_TRUE(ok) << c.name;
  return out;
}

void write_case(const Case& c) {
  std::string text;
  JsonWriter w(text);
  w.begin_object();
  w.field("format", "guff.state-vector.v1").field("name", c.name).field("note", c.note).field("type", "tiny");
  w.field("expect", c.reject.empty() ? "decode" : "reject");
  if (!c.reject.empty()) w.field("status", c.reject);
  if (c.baseline) {
    w.key("baseline");
    write_state(w, *c.baseline);
    w.field("ticks", c.ticks);
  }
  if (c.state) {
    w.key("state");
    write_state(w, *c.state);
  }
  w.field("payload_hex", to_hex(c.reject.empty() ? encode(c) : c.payload));
  w.end_object();
  std::filesystem::create_directories(state_dir());
  std::ofstream(state_dir() + "/" + c.name + ".json") << text << "\n";
}

TEST(AnimStateGolden, Vectors) {
  const auto seqs = test::tiny_type()->sequences();
  const bool write = std::getenv("GUFF_WRITE_STATE_VECTORS") != nullptr;
  size_t checked = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    if (write) write_case(c);
    const std::string text = test::read_file(state_dir() + "/" + c.name + ".json");
    auto json = read_json(text, c.name + ".json");
    ASSERT_TRUE(json.ok()) << json.error().to_string();
    EXPECT_EQ(member(*json, "format").text, "guff.state-vector.v1");
    const std::string payload = from_hex(member(*json, "payload_hex").text);
    std::vector<Transform> base_pose, want_pose;
    std::optional<AnimState> baseline;
    if (json->find("baseline")) baseline = read_state(member(*json, "baseline"), base_pose);
    EXPECT_EQ(baseline.has_value(), c.baseline.has_value());
    std::vector<Transform> storage(2);
    AnimState got;
    const StateDecode status = decode_anim_state(payload, seqs, baseline ? &*baseline : nullptr, got, storage);
    if (member(*json, "expect").text == "reject") {
      EXPECT_EQ(to_string(status), member(*json, "status").text);
      EXPECT_EQ(to_string(status), c.reject);
      EXPECT_EQ(payload, c.payload);
    } else {
      // The file's state is the code's, the code encodes it to the file's bytes, and the bytes
      // decode to it bit for bit.
      const AnimState want = read_state(member(*json, "state"), want_pose);
      ASSERT_TRUE(c.state.has_value());
      EXPECT_TRUE(world::same_anim_state(want, *c.state));
      if (baseline) {
        EXPECT_TRUE(world::same_anim_state(*baseline, *c.baseline));
      }
      EXPECT_EQ(to_hex(encode(c)), to_hex(payload));
      ASSERT_EQ(status, StateDecode::kOk);
      EXPECT_TRUE(world::same_anim_state(got, want));
      std::string again;
      EXPECT_TRUE(baseline
                      ? encode_anim_state_delta(seqs, got, *baseline, uint32_t(member(*json, "ticks").number), again)
                      : encode_anim_state(seqs, got, again));
      EXPECT_EQ(to_hex(again), to_hex(payload));
    }
    ++checked;
  }
  EXPECT_GE(checked, 25u);
}

// The sizes the specification quotes.
TEST(AnimStateGolden, Sizes) {
  std::map<std::string, size_t> size;
  for (const Case& c : cases())
    if (c.state) size[c.name] = encode(c).size();
  EXPECT_EQ(size["delta_clocks_only"], 3u);
  EXPECT_EQ(size["delta_chain_kept"], 3u);
  EXPECT_EQ(size["delta_pose_kept"], 3u);
  EXPECT_EQ(size["delta_blend_ends"], 3u);
  EXPECT_EQ(size["absolute_playing"], 1u + 2u + 1u + 8u + 8u);
}

// ---- round trips and hostile bytes ----------------------------------------------------------------

TEST(AnimStateCodec, RoundTripsAbsoluteAndDelta) {
  const auto seqs = test::tiny_type()->sequences();
  for (const Case& c : cases()) {
    if (!c.state) continue;
    SCOPED_TRACE(c.name);
    std::string bytes;
    ASSERT_TRUE(encode_anim_state(seqs, *c.state, bytes));
    std::vector<Transform> storage(2);
    AnimState got;
    ASSERT_EQ(decode_anim_state(bytes, seqs, nullptr, got, storage), StateDecode::kOk);
    EXPECT_TRUE(world::same_anim_state(got, *c.state));
    // Against itself: nothing changes in 0 ticks, so the record is 3 bytes.
    bytes.clear();
    ASSERT_TRUE(encode_anim_state_delta(seqs, *c.state, *c.state, 0, bytes));
    EXPECT_EQ(bytes.size(), 3u);
    // The decoder may write over its baseline (out aliases it, storage is its pose's).
    AnimState same = got;
    ASSERT_EQ(decode_anim_state(bytes, seqs, &same, same, storage), StateDecode::kOk);
    EXPECT_TRUE(world::same_anim_state(same, *c.state));
  }
}

TEST(AnimStateCodec, EncoderRefusesWhatItCannotSend) {
  const auto seqs = test::tiny_type()->sequences();
  std::string out;
  AnimState bad = playing(5, 1.0);
  EXPECT_FALSE(encode_anim_state(seqs, bad, out));
  AnimState odd = playing(0, 1.0);
  odd.core.elapsed = 1.0;  // not canonical: a blend value without a blend
  EXPECT_FALSE(encode_anim_state(seqs, odd, out));
  EXPECT_FALSE(encode_anim_state_delta(seqs, playing(0, 1.0), playing(0, 0.0), kMaxDeltaTicks + 1, out));
  EXPECT_TRUE(out.empty());
}

TEST(AnimStateCodec, HostileBytesNeverDecodeWrong) {
  const auto seqs = test::tiny_type()->sequences();
  std::mt19937 rng(12);
  size_t accepted = 0, refused = 0;
  for (const Case& c : cases()) {
    if (!c.state) continue;
    const std::string bytes = encode(c);
    const AnimState* base = c.baseline ? &*c.baseline : nullptr;
    std::vector<Transform> storage(2);
    AnimState got;
    // Every strict prefix is refused.
    for (size_t n = 0; n < bytes.size(); ++n)
      EXPECT_NE(decode_anim_state(bytes.substr(0, n), seqs, base, got, storage), StateDecode::kOk)
          << c.name << " prefix " << n;
    // Random damage: whatever is accepted is a valid, canonical state that encodes back to the bytes.
    for (int k = 0; k < 400; ++k) {
      std::string b = bytes;
      b[rng() % b.size()] ^= static_cast<char>(1u << (rng() % 8));
      if (rng() % 4 == 0) b.push_back(static_cast<char>(rng()));
      AnimState s;
      if (decode_anim_state(b, seqs, base, s, storage) != StateDecode::kOk) {
        ++refused;
        continue;
      }
      ++accepted;
      EXPECT_TRUE(world::valid_anim_state(seqs, s));
      EXPECT_TRUE(world::canonical_anim_state(s));
      AnimStateHeader h;
      ASSERT_TRUE(read_anim_state_header(b, h));
      std::string again;
      ASSERT_TRUE(h.delta ? encode_anim_state_delta(seqs, s, *base, h.ticks, again)
                          : encode_anim_state(seqs, s, again));
      EXPECT_EQ(to_hex(again), to_hex(b)) << c.name;
    }
  }
  EXPECT_GT(accepted, 100u);
  EXPECT_GT(refused, 100u);
}

TEST(AnimStateCodec, HeaderNamesTheBaseline) {
  AnimStateHeader h;
  ASSERT_TRUE(read_anim_state_header(from_hex("020700"), h));
  EXPECT_TRUE(h.delta);
  EXPECT_EQ(h.ticks, 7u);
  ASSERT_TRUE(read_anim_state_header(from_hex("0100"), h));
  EXPECT_FALSE(h.delta);
  EXPECT_FALSE(read_anim_state_header(from_hex("0281"), h));
  EXPECT_FALSE(read_anim_state_header("", h));
}

}  // namespace
}  // namespace guff::net
