// POSE_JOINTS_QUANTIZED_DELTA (guff/wire/joints_delta_codec.h, docs/wire-format.md
// "POSE_JOINTS_QUANTIZED_DELTA"): on every clip of the sample soldier, Bob and BoarMan played at
// 30 fps, a chain of deltas decodes to exactly the codes (and pose) a key of the same pose gives,
// within the documented bounds, at the documented size; loss and reordering never produce a wrong
// pose; hostile records are rejected; and the golden vectors in tests/data/wire/delta/ match.
//
// Regenerate the vectors (only on purpose; review the diff):
//   GUFF_WRITE_WIRE_VECTORS=1 build/release/bin/guff_tests --gtest_filter='JointsDeltaGolden.*'
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/rig/model.h"
#include "guff/sample/soldier.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"
#include "support/test_support.h"

namespace guff::net {
namespace {

struct Asset {
  std::string name;
  Model model;
  std::vector<std::shared_ptr<const Clip>> clips;
};

Asset soldier() {
  Asset a;
  a.name = "soldier";
  const sample::SampleCharacter s = sample::make_soldier();
  auto m = build_model(s.mesh, "soldier.md5mesh");
  EXPECT_TRUE(m.ok());
  a.model = *m;
  for (const sample::SampleClip& c : s.clips) {
    auto clip = Clip::build(c.anim, *a.model.skeleton, c.name);
    EXPECT_TRUE(clip.ok()) << c.name;
    if (clip.ok()) a.clips.push_back(*clip);
  }
  return a;
}

Asset real_asset(const std::string& mesh, const std::string& anim) {
  Asset a;
  a.name = mesh;
  auto m = load_model(test::md5_data_dir() + "/" + mesh);
  EXPECT_TRUE(m.ok()) << m.error().to_string();
  if (m.ok()) a.model = *m;
  if (!anim.empty() && m.ok()) {
    auto clip = load_clip(test::md5_data_dir() + "/" + anim, *a.model.skeleton);
    EXPECT_TRUE(clip.ok()) << clip.error().to_string();
    if (clip.ok()) a.clips.push_back(*clip);
  }
  return a;
}

// The type's step as guffd chooses it (TypeCatalogue): over the bind pose and every clip key.
float type_step(const Asset& a) {
  float range = largest_translation(a.model.skeleton->bind_local());
  for (const auto& clip : a.clips)
    for (int f = 0; f < clip->num_frames(); ++f) range = largest_translation(clip->keyframe(f), range);
  return joints_delta_step(range);
}

// The clip played at 30 fps from its start: one pose per frame for one pass (and the bind pose
// alone for a model without clips, twice, so that the second is a delta).
std::vector<std::vector<Transform>> poses_at_30fps(const Asset& a, const Clip* clip) {
  std::vector<std::vector<Transform>> out;
  const auto bind = a.model.skeleton->bind_local();
  if (clip == nullptr) {
    out.assign(2, std::vector<Transform>(bind.begin(), bind.end()));
    return out;
  }
  const double per_frame = static_cast<double>(clip->frame_rate()) / 30.0;
  for (int i = 0;; ++i) {
    const double p = i * per_frame;
    if (p > clip->last_position()) break;
    std::vector<Transform> pose(static_cast<size_t>(clip->num_joints()));
    SampleJob job;
    job.clip = clip;
    job.position = static_cast<float>(p);
    job.output = pose;
    EXPECT_TRUE(job.run());
    out.push_back(std::move(pose));
  }
  return out;
}

bool same_bits(std::span<const Transform> a, std::span<const Transform> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Transform)) == 0;
}

struct ChainFigures {
  size_t records = 0, bytes = 0, joints = 0;
};

// Key, then each pose a delta against the one before; checks every record and adds the deltas' sizes.
void check_chain(const Asset& a, const Clip* clip, float step, const std::string& label, ChainFigures& fig) {
  const auto bind = a.model.skeleton->bind_local();
  const size_t n = bind.size();
  std::vector<JointCode> prev(n), codes(n), decoded(n), held(n);
  std::vector<Transform> pose(n), key_pose(n), absolute(n);
  float held_step = 0.0f;
  const auto poses = poses_at_30fps(a, clip);
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::vector<Transform>& in = poses[i];
    quantize_joints(in, bind, step, codes);
    std::string rec;
    if (i == 0) encode_joints_key(codes, step, rec);
    else encode_joints_delta(codes, prev, step, 1, rec);
    float got_step = 0.0f;
    EXPECT_EQ(decode_joint_codes(rec, i == 0 ? std::span<const JointCode>() : held, held_step, decoded, got_step),
              JointsDecode::kOk)
        << label << " frame " << i;
    EXPECT_EQ(got_step, step);
    EXPECT_TRUE(decoded == codes) << label << " frame " << i << ": the codes differ from the encoder's";
    ASSERT_TRUE(joints_of_codes(decoded, got_step, bind, pose));
    // A key of the same pose decodes to the same bits.
    std::string key;
    encode_joints_key(codes, step, key);
    std::vector<JointCode> from_key(n);
    float key_step = 0.0f;
    ASSERT_EQ(decode_joint_codes(key, {}, 0.0f, from_key, key_step), JointsDecode::kOk);
    ASSERT_TRUE(joints_of_codes(from_key, key_step, bind, key_pose));
    EXPECT_TRUE(same_bits(pose, key_pose)) << label << " frame " << i;
    // Rotations are POSE_JOINTS_QUANTIZED's, bit for bit.
    std::string abs;
    encode_joints_quantized(in, bind, abs);
    ASSERT_TRUE(decode_joints_quantized(abs, bind, absolute));
    for (size_t j = 0; j < n; ++j) {
      EXPECT_EQ(std::memcmp(&pose[j].rotation, &absolute[j].rotation, sizeof(Quat)), 0)
          << label << " frame " << i << " joint " << j;
      EXPECT_LE(rotation_angle_between(pose[j].rotation, in[j].rotation), kMaxRotationError);
      const bool sent = (codes[j].rotation & kJointSentBit) != 0;
      for (int c = 0; c < 3; ++c) {
        const double e = std::fabs(double(pose[j].translation[c]) - double(in[j].translation[c]));
        const double bound = sent ? joints_delta_translation_bound(step, in[j].translation[c]) : kStaticTolerance;
        EXPECT_LE(e, bound) << label << " frame " << i << " joint " << j << " component " << c;
      }
    }
    if (i > 0) {
      ++fig.records;
      fig.bytes += rec.size();
      fig.joints += n;
    }
    prev = codes;
    held = decoded;
    held_step = got_step;
  }
}

// Returns the deltas' mean size in bytes.
double report_and_check(const Asset& a, double max_bytes_per_joint) {
  const float step = type_step(a);
  ChainFigures all;
  std::vector<const Clip*> clips;
  for (const auto& c : a.clips) clips.push_back(c.get());
  if (clips.empty()) clips.push_back(nullptr);
  for (const Clip* clip : clips) {
    const std::string label = a.name + " " + (clip ? clip->name() : std::string("bind pose"));
    ChainFigures f;
    check_chain(a, clip, step, label, f);
    if (f.records == 0) continue;
    std::printf("[ %-28s %4zu deltas at 30 fps: %.3f bytes/joint, %.1f bytes/record ]\n", label.c_str(), f.records,
                double(f.bytes) / double(f.joints), double(f.bytes) / double(f.records));
    all.records += f.records;
    all.bytes += f.bytes;
    all.joints += f.joints;
  }
  EXPECT_GT(all.records, 0u);
  if (all.records == 0) return 0.0;
  const double per_joint = double(all.bytes) / double(all.joints);
  std::printf("[ %s: %.3f bytes/joint over %zu deltas (bound %.2f), step %.3g ]\n", a.name.c_str(), per_joint,
              all.records, max_bytes_per_joint, double(step));
  EXPECT_LE(per_joint, max_bytes_per_joint);
  return double(all.bytes) / double(all.records);
}

// The target for the soldier: at most 1.5 bytes per joint on average.
TEST(JointsDelta, SoldierClipsAt30fpsExactAndSmall) { report_and_check(soldier(), 1.5); }

TEST(JointsDelta, BobAndBoarManAt30fpsExactAndSmall) {
  GUFF_REQUIRE_MD5_DATA();
  report_and_check(real_asset("Bob.md5mesh", "Bob.md5anim"), 1.5);
  // BoarMan has one joint and no clip: its unchanged pose is the smallest delta there is, the
  // 5-byte header (kind, ticks, check, orders) and one byte holding the joint's "unchanged" bit.
  const Asset boar = real_asset("BoarMan.md5mesh", "");
  ASSERT_EQ(boar.model.skeleton->num_joints(), 1);
  EXPECT_EQ(report_and_check(boar, 6.0), 6.0);
}

// Records that never arrive, arrive late or out of order, and a receiver that lost its history:
// a decoded pose is either exactly the key decode of what was sent or refused (kNoBaseline /
// kBaselineMismatch), never wrong. The sender deltas against the newest tick the receiver
// acknowledged, as the publisher does; the receiver keeps the codes of the last 16 ticks it decoded.
TEST(JointsDelta, LossReorderingAndResetNeverGiveAWrongPose) {
  const Asset a = soldier();
  const float step = type_step(a);
  const auto bind = a.model.skeleton->bind_local();
  const size_t n = bind.size();
  std::vector<std::vector<Transform>> poses;
  for (const auto& clip : a.clips)
    for (auto& p : poses_at_30fps(a, clip.get())) poses.push_back(std::move(p));
  std::mt19937 rng(42u);
  struct Sent {
    uint64_t tick;
    std::string record;
    std::vector<JointCode> codes;
  };
  std::map<uint64_t, std::vector<JointCode>> sender_history;  // what was sent, by tick
  std::map<uint64_t, std::vector<JointCode>> receiver_history;
  uint64_t acked = 0;  // 0: none
  std::vector<Sent> in_flight;
  size_t decoded_ok = 0, refused = 0, keys = 0;
  std::vector<JointCode> out(n);
  std::vector<Transform> pose(n), expect(n);
  for (uint64_t tick = 1; tick <= poses.size(); ++tick) {
    Sent s{tick, {}, std::vector<JointCode>(n)};
    quantize_joints(poses[tick - 1], bind, step, s.codes);
    const auto base = sender_history.find(acked);
    if (acked != 0 && base != sender_history.end()) {
      encode_joints_delta(s.codes, base->second, step, static_cast<uint32_t>(tick - acked), s.record);
    } else {
      encode_joints_key(s.codes, step, s.record);
      ++keys;
    }
    sender_history[tick] = s.codes;
    if (sender_history.size() > 16) sender_history.erase(sender_history.begin());
    if (rng() % 5 != 0) in_flight.push_back(std::move(s));  // one in five is lost
    if (rng() % 97 == 0) receiver_history.clear();          // the receiver forgets everything
    // Deliver a random one of those in flight (reordering), sometimes none.
    while (!in_flight.empty() && rng() % 3 != 0) {
      const size_t k = rng() % in_flight.size();
      Sent got = std::move(in_flight[k]);
      in_flight.erase(in_flight.begin() + static_cast<ptrdiff_t>(k));
      JointsRecordHeader h;
      ASSERT_TRUE(read_joints_record_header(got.record, h));
      std::span<const JointCode> baseline;
      if (h.delta) {
        const auto it = receiver_history.find(got.tick - h.ticks);
        if (it != receiver_history.end()) baseline = it->second;
      }
      float got_step = 0.0f;
      const JointsDecode d = decode_joint_codes(got.record, baseline, step, out, got_step);
      if (d != JointsDecode::kOk) {
        ASSERT_TRUE(d == JointsDecode::kNoBaseline || d == JointsDecode::kBaselineMismatch) << to_string(d);
        ++refused;
        acked = 0;  // "missing baseline": the sender falls back to a key
        continue;
      }
      ASSERT_TRUE(out == got.codes) << "tick " << got.tick << ": a wrong pose";
      ASSERT_TRUE(joints_of_codes(out, got_step, bind, pose));
      ASSERT_TRUE(joints_of_codes(got.codes, step, bind, expect));
      ASSERT_TRUE(same_bits(pose, expect));
      receiver_history[got.tick] = out;
      if (receiver_history.size() > 16) receiver_history.erase(receiver_history.begin());
      acked = std::max(acked, got.tick);
      ++decoded_ok;
    }
  }
  std::printf("[ %zu ticks: %zu decoded, %zu refused (no baseline), %zu keys ]\n", poses.size(), decoded_ok, refused,
              keys);
  EXPECT_GT(decoded_ok, poses.size() / 2);
  EXPECT_GT(refused, 0u);  // the schedule above does exercise the refusals
}

// A receiver that holds a different record for the baseline's tick (a reconnect, a bug) is told
// so by the check, rather than decoding a wrong pose.
TEST(JointsDelta, ADifferentBaselineIsNoticed) {
  const Asset a = soldier();
  const float step = type_step(a);
  const auto bind = a.model.skeleton->bind_local();
  const auto poses = poses_at_30fps(a, a.clips[0].get());
  ASSERT_GE(poses.size(), 3u);
  const size_t n = bind.size();
  std::vector<JointCode> c0(n), c1(n), c2(n), out(n);
  quantize_joints(poses[0], bind, step, c0);
  quantize_joints(poses[1], bind, step, c1);
  quantize_joints(poses[2], bind, step, c2);
  std::string rec;
  encode_joints_delta(c2, c1, step, 1, rec);
  float s = 0.0f;
  EXPECT_EQ(decode_joint_codes(rec, c0, step, out, s), JointsDecode::kBaselineMismatch);
  EXPECT_EQ(decode_joint_codes(rec, c1, step * 2.0f, out, s), JointsDecode::kBaselineMismatch);
  EXPECT_EQ(decode_joint_codes(rec, {}, step, out, s), JointsDecode::kNoBaseline);
  EXPECT_EQ(decode_joint_codes(rec, c1, step, out, s), JointsDecode::kOk);
  EXPECT_TRUE(out == c2);
  // Decoding in place over the baseline works (the SDK's history does it).
  std::vector<JointCode> in_place = c1;
  EXPECT_EQ(decode_joint_codes(rec, in_place, step, in_place, s), JointsDecode::kOk);
  EXPECT_TRUE(in_place == c2);
}

// Every prefix of a valid record is refused, and so is every single-bit flip that makes the layout
// wrong (the ones that keep it valid decode to some codes, never out of range).
TEST(JointsDelta, TruncatedAndFlippedRecordsAreRefused) {
  const Asset a = soldier();
  const float step = type_step(a);
  const auto bind = a.model.skeleton->bind_local();
  const auto poses = poses_at_30fps(a, a.clips[0].get());
  const size_t n = bind.size();
  std::vector<JointCode> c0(n), c1(n), out(n);
  quantize_joints(poses[0], bind, step, c0);
  quantize_joints(poses[1], bind, step, c1);
  for (bool delta : {false, true}) {
    std::string rec;
    if (delta) encode_joints_delta(c1, c0, step, 1, rec);
    else encode_joints_key(c1, step, rec);
    float s = 0.0f;
    for (size_t len = 0; len < rec.size(); ++len)
      EXPECT_NE(decode_joint_codes(std::string_view(rec).substr(0, len), c0, step, out, s), JointsDecode::kOk)
          << (delta ? "delta" : "key") << " cut to " << len << " of " << rec.size();
    EXPECT_EQ(decode_joint_codes(rec + std::string(1, '\0'), c0, step, out, s), JointsDecode::kMalformed);
    for (size_t bit = 0; bit < rec.size() * 8; ++bit) {
      std::string bad = rec;
      bad[bit / 8] = static_cast<char>(bad[bit / 8] ^ (1 << (bit % 8)));
      if (decode_joint_codes(bad, c0, step, out, s) != JointsDecode::kOk) continue;
      for (const JointCode& c : out) {
        for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(c.t[k]), kMaxTranslationCode);
        ASSERT_EQ(c.rotation >> 30, 0u);
      }
    }
  }
}

// Translations far beyond the type's range are clamped to the code range, not wrapped.
TEST(JointsDelta, CodesStayInRange) {
  std::vector<Transform> in(2), bind(2), out(2);
  in[0].translation = Vec3(1e30f, -1e30f, std::nanf(""));
  in[1].translation = Vec3(0.5f, -0.25f, 0.0f);
  std::vector<JointCode> codes(2), dec(2);
  const float step = joints_delta_step(1.0f);
  quantize_joints(in, bind, step, codes);
  EXPECT_EQ(codes[0].t[0], kMaxTranslationCode);
  EXPECT_EQ(codes[0].t[1], -kMaxTranslationCode);
  EXPECT_EQ(codes[0].t[2], 0);
  std::string rec;
  encode_joints_key(codes, step, rec);
  float s = 0.0f;
  ASSERT_EQ(decode_joint_codes(rec, {}, 0.0f, dec, s), JointsDecode::kOk);
  EXPECT_TRUE(dec == codes);
  ASSERT_TRUE(joints_of_codes(dec, s, bind, out));
  EXPECT_LE(std::fabs(out[1].translation.x - 0.5f), joints_delta_translation_bound(step, 0.5f));
}

// ---- golden vectors (tests/data/wire/delta/) ----------------------------------------------------
// A vector is a chain of records decoded in order, each a key or a delta against the record
// `baseline_ticks` before it, with the codes and the pose each must decode to; or a single record
// that must be refused with a given status (with the baseline it is decoded against, if any).

using Row = std::vector<double>;

struct Record {
  uint32_t baseline_ticks = 0;  // 0: a key
  std::vector<Transform> input;
  std::string payload;
  std::vector<JointCode> codes;
  std::vector<Transform> decoded;
};
struct Vector {
  std::string name, note;
  std::vector<Transform> bind;
  float step = 0.0f;
  std::vector<Record> records;  // decode vectors
  bool reject = false;
  std::string status;               // reject: the JointsDecode name
  int count = 0;                    // reject: the type's joint count
  std::vector<JointCode> baseline;  // reject: the baseline given (empty: none)
};

Transform tq(float tx, float ty, float tz, float qx, float qy, float qz, float qw) {
  return Transform{Vec3(tx, ty, tz), Quat(qw, qx, qy, qz)};
}

const char* status_name(JointsDecode d) {
  switch (d) {
    case JointsDecode::kOk: return "ok";
    case JointsDecode::kMalformed: return "malformed";
    case JointsDecode::kNoBaseline: return "no_baseline";
    case JointsDecode::kBaselineMismatch: return "baseline_mismatch";
    case JointsDecode::kCountMismatch: return "count_mismatch";
  }
  return "?";
}

std::vector<Vector> make_vectors() {
  std::vector<Vector> out;
  const std::vector<Transform> bind3 = {tq(0, 0, 0, 0, 0, 0, 1), tq(0, 10, 0, 0, 0, 0, 1), tq(0, 0, 5.5f, 0, 0, 0, 1)};
  const float step = joints_delta_step(12.0f);
  const auto chain = [&](std::string name, std::string note,
                         std::vector<std::pair<uint32_t, std::vector<Transform>>> recs) {
    Vector v;
    v.name = std::move(name);
    v.note = std::move(note);
    v.bind = bind3;
    v.step = step;
    for (auto& [ticks, pose] : recs) {
      Record r;
      r.baseline_ticks = ticks;
      r.input = std::move(pose);
      v.records.push_back(std::move(r));
    }
    out.push_back(std::move(v));
  };
  const Transform rest0 = bind3[0], rest1 = bind3[1], rest2 = bind3[2];
  chain("delta_key_at_rest",
        "a key of the bind pose: every rotation the identity (codes 256 256 256 are the key "
        "reference, but the identity quantizes to 255 or 256), nothing sent",
        {{0, {rest0, rest1, rest2}}});
  chain("delta_walk_like",
        "a key, then three deltas one tick apart: joint 0 translates (sent), joint 1 turns a little each "
        "tick, joint 2 stays (1 bit)",
        {{0, {tq(0.5f, 0, 40.0f, 0, 0, 0, 1), tq(0, 10, 0, 0.1f, 0, 0, 0.99498744f), rest2}},
         {1, {tq(0.75f, 0.01f, 40.1f, 0, 0, 0, 1), tq(0, 10, 0, 0.11f, 0, 0, 0.99393160f), rest2}},
         {1, {tq(1.0f, 0.02f, 40.2f, 0, 0, 0, 1), tq(0, 10, 0, 0.12f, 0.01f, 0, 0.99272161f), rest2}},
         {1, {tq(1.25f, 0.03f, 40.1f, 0, 0, 0, 1), tq(0, 10, 0, 0.13f, 0.02f, 0, 0.99131230f), rest2}}});
  chain("delta_largest_changes_and_older_baseline",
        "joint 1's largest component changes from w to x (sent raw); the third record deltas against "
        "the first (2 ticks back: the second was not acknowledged); joint 0 stops being sent",
        {{0, {tq(3.0f, 0, 0, 0, 0, 0, 1), tq(0, 10, 0, 0.6f, 0, 0, 0.8f), rest2}},
         {1, {tq(3.0f, 0, 0, 0, 0, 0, 1), tq(0, 10, 0, 0.8f, 0, 0, 0.6f), rest2}},
         {2, {rest0, tq(0, 10, 0, 0.8f, 0, 0, 0.6f), tq(-12.0f, 12.0f, 0.001f, 0, 0, 0.38268343f, 0.9238795f)}}});
  // Rejections.
  const auto reject = [&](std::string name, std::string note, JointsDecode status, int count, std::string payload,
                          std::vector<JointCode> baseline = {}) {
    Vector v;
    v.name = std::move(name);
    v.note = std::move(note);
    v.bind = bind3;
    v.step = step;
    v.reject = true;
    v.status = status_name(status);
    v.count = count;
    Record r;
    r.payload = std::move(payload);
    v.records.push_back(std::move(r));
    v.baseline = std::move(baseline);
    out.push_back(std::move(v));
  };
  std::string step_bytes(4, '\0');
  std::memcpy(step_bytes.data(), &step, 4);
  const std::string key1 =
      std::string("\x01\x01\x00", 3) + step_bytes + std::string("\x00\x00", 2);  // 1 joint unchanged
  const std::vector<JointCode> base1 = {kKeyReference};
  const uint16_t check1 = joint_codes_check(base1, step);
  const std::string check1_bytes{static_cast<char>(check1 & 0xff), static_cast<char>(check1 >> 8)};
  reject("reject_delta_kind", "kind 3 is not a record kind", JointsDecode::kMalformed, 1,
         std::string("\x03\x01\x00", 3) + step_bytes + std::string("\x00\x00", 2));
  reject("reject_delta_count", "a key of 1 joint for a type of 2", JointsDecode::kCountMismatch, 2, key1);
  reject("reject_delta_zero_step", "a key whose step is 0", JointsDecode::kMalformed, 1,
         std::string("\x01\x01\x00\x00\x00\x00\x00\x00\x00", 9));
  reject("reject_delta_trailing", "a whole byte after the bit stream", JointsDecode::kMalformed, 1,
         key1 + std::string(1, '\0'));
  reject("reject_delta_padding", "a padding bit set", JointsDecode::kMalformed, 1,
         std::string("\x01\x01\x00", 3) + step_bytes + std::string("\x00\x02", 2));
  reject("reject_delta_rotation_order", "kr = 10", JointsDecode::kMalformed, 1,
         std::string("\x01\x01\x00", 3) + step_bytes + std::string("\x0a\x00", 2));
  reject("reject_delta_no_baseline", "a delta and no baseline held", JointsDecode::kNoBaseline, 1,
         std::string("\x02\x01", 2) + check1_bytes + std::string("\x00\x00", 2));
  reject("reject_delta_check", "a delta whose check is not the held baseline's", JointsDecode::kBaselineMismatch, 1,
         std::string("\x02\x01", 2) +
             std::string{static_cast<char>(check1 & 0xff), static_cast<char>((check1 >> 8) ^ 1)} +
             std::string("\x00\x00", 2),
         base1);
  reject("reject_delta_zero_ticks", "ticks = 0", JointsDecode::kMalformed, 1,
         std::string("\x02\x00", 2) + check1_bytes + std::string("\x00\x00", 2), base1);
  reject("reject_delta_overlong_ticks", "ticks = 1 as two varint bytes (not minimal)", JointsDecode::kMalformed, 1,
         std::string("\x02\x81\x00", 3) + check1_bytes + std::string("\x00\x00", 2), base1);
  reject("reject_delta_wrapping_ticks", "ticks = 2^32 + 1 as a 5-byte varint (would read as 1 in 32 bits)",
         JointsDecode::kMalformed, 1,
         std::string("\x02\x81\x80\x80\x80\x10", 6) + check1_bytes + std::string("\x00\x00", 2), base1);
  reject("reject_delta_too_many_ticks", "ticks = 4097", JointsDecode::kMalformed, 1,
         std::string("\x02\x81\x20", 3) + check1_bytes + std::string("\x00\x00", 2), base1);
  // changed, not raw, residual of code 0 = +300 (zigzag 600 with kr 0 is 10 zeros... ) pushes 256 out of range.
  {
    // Bits: changed 1, raw 0, then EG0(zigzag(+256)) = EG0(512): m = 513, z = 9: 9 zeros, a one, 9 bits.
    std::string bits;
    std::vector<int> b = {1, 0};
    for (int i = 0; i < 9; ++i) b.push_back(0);
    b.push_back(1);
    for (int i = 0; i < 9; ++i) b.push_back((513 >> i) & 1);
    while (b.size() % 8) b.push_back(0);
    for (size_t i = 0; i < b.size(); i += 8) {
      int byte = 0;
      for (int k = 0; k < 8; ++k) byte |= b[i + static_cast<size_t>(k)] << k;
      bits.push_back(static_cast<char>(byte));
    }
    reject("reject_delta_rotation_out_of_range", "a residual that takes a rotation code to 512",
           JointsDecode::kMalformed, 1, std::string("\x01\x01\x00", 3) + step_bytes + std::string("\x00", 1) + bits);
  }
  return out;
}

// JSON: numbers as the shortest decimal that reads back as the same float32.
std::string jf(float v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string json_joints(const std::vector<Transform>& js, const char* indent) {
  std::string s = "[";
  for (size_t i = 0; i < js.size(); ++i) {
    const Transform& t = js[i];
    s += std::string(i ? "," : "") + "\n" + indent + "[" + jf(t.translation.x) + ", " + jf(t.translation.y) + ", " +
         jf(t.translation.z) + ", " + jf(t.rotation.x) + ", " + jf(t.rotation.y) + ", " + jf(t.rotation.z) + ", " +
         jf(t.rotation.w) + "]";
  }
  return s + "]";
}
std::string json_codes(const std::vector<JointCode>& cs) {
  std::string s = "[";
  for (size_t i = 0; i < cs.size(); ++i)
    s += std::string(i ? ", " : "") + "[" + std::to_string(cs[i].rotation) + ", " + std::to_string(cs[i].t[0]) + ", " +
         std::to_string(cs[i].t[1]) + ", " + std::to_string(cs[i].t[2]) + "]";
  return s + "]";
}
std::string hex(std::string_view bytes) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (char ch : bytes) {
    s += d[static_cast<uint8_t>(ch) >> 4];
    s += d[static_cast<uint8_t>(ch) & 15];
  }
  return s;
}
std::string from_hex(const std::string& h) {
  std::string out;
  for (size_t i = 0; i + 1 < h.size(); i += 2) out += static_cast<char>(std::stoi(h.substr(i, 2), nullptr, 16));
  return out;
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

std::string to_json(const Vector& v) {
  std::string s = "{\n  \"format\": \"guff.delta-vector.v1\",\n";
  s += "  \"name\": " + quoted(v.name) + ",\n  \"note\": " + quoted(v.note) + ",\n";
  s += std::string("  \"expect\": \"") + (v.reject ? "reject" : "decode") + "\",\n";
  s += "  \"bind_local\": " + json_joints(v.bind, "    ") + ",\n";
  s += "  \"step\": " + jf(v.step) + ",\n";
  if (v.reject) {
    s += "  \"count\": " + std::to_string(v.count) + ",\n";
    s += "  \"baseline\": " + json_codes(v.baseline) + ",\n";
    s += "  \"status\": \"" + v.status + "\",\n";
    s += "  \"payload_hex\": \"" + hex(v.records[0].payload) + "\"\n}\n";
    return s;
  }
  s += "  \"records\": [";
  for (size_t i = 0; i < v.records.size(); ++i) {
    const Record& r = v.records[i];
    s += std::string(i ? "," : "") + "\n    {\n      \"baseline_ticks\": " + std::to_string(r.baseline_ticks) + ",\n";
    s += "      \"input\": " + json_joints(r.input, "        ") + ",\n";
    s += "      \"payload_hex\": \"" + hex(r.payload) + "\",\n";
    s += "      \"codes\": " + json_codes(r.codes) + ",\n";
    s += "      \"decoded\": " + json_joints(r.decoded, "        ") + "\n    }";
  }
  return s + "\n  ]\n}\n";
}

// Encodes (generating) or checks one decode vector's chain against the codec.
void run_chain(Vector& v, bool generate) {
  const size_t n = v.bind.size();
  for (size_t i = 0; i < v.records.size(); ++i) {
    Record& r = v.records[i];
    SCOPED_TRACE(v.name + " record " + std::to_string(i));
    std::vector<JointCode> codes(n);
    quantize_joints(r.input, v.bind, v.step, codes);
    std::string payload;
    if (r.baseline_ticks == 0) {
      encode_joints_key(codes, v.step, payload);
    } else {
      ASSERT_LE(r.baseline_ticks, i);
      encode_joints_delta(codes, v.records[i - r.baseline_ticks].codes, v.step, r.baseline_ticks, payload);
    }
    if (generate) r.payload = payload;
    EXPECT_EQ(hex(payload), hex(r.payload)) << "the encoder's bytes differ from the vector's";
    std::vector<JointCode> dec(n);
    float s = 0.0f;
    const std::span<const JointCode> base = r.baseline_ticks == 0
                                                ? std::span<const JointCode>()
                                                : std::span<const JointCode>(v.records[i - r.baseline_ticks].codes);
    ASSERT_EQ(decode_joint_codes(r.payload, base, v.step, dec, s), JointsDecode::kOk);
    std::vector<Transform> pose(n);
    ASSERT_TRUE(joints_of_codes(dec, s, v.bind, pose));
    if (generate) {
      r.codes = dec;
      r.decoded = pose;
    }
    EXPECT_TRUE(dec == r.codes);
    EXPECT_TRUE(same_bits(pose, r.decoded)) << "decoded values differ from the vector's";
  }
}

std::string delta_dir() { return std::string(GUFF_SOURCE_DIR) + "/tests/data/wire/delta"; }

using google::protobuf::Value;
std::vector<Transform> read_joints(const Value& v) {
  std::vector<Transform> out;
  for (const Value& r : v.list_value().values()) {
    const auto& x = r.list_value().values();
    out.push_back(tq(float(x[0].number_value()), float(x[1].number_value()), float(x[2].number_value()),
                     float(x[3].number_value()), float(x[4].number_value()), float(x[5].number_value()),
                     float(x[6].number_value())));
  }
  return out;
}
std::vector<JointCode> read_codes(const Value& v) {
  std::vector<JointCode> out;
  for (const Value& r : v.list_value().values()) {
    const auto& x = r.list_value().values();
    JointCode c;
    c.rotation = static_cast<uint32_t>(x[0].number_value());
    for (int k = 0; k < 3; ++k) c.t[k] = static_cast<int32_t>(x[k + 1].number_value());
    out.push_back(c);
  }
  return out;
}

Vector read_vector(const std::string& path) {
  google::protobuf::Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(test::read_file(path), &s);
  EXPECT_TRUE(status.ok()) << path << ": " << status.ToString();
  const auto& f = s.fields();
  Vector v;
  EXPECT_EQ(f.at("format").string_value(), "guff.delta-vector.v1") << path;
  v.name = f.at("name").string_value();
  v.note = f.at("note").string_value();
  v.reject = f.at("expect").string_value() == "reject";
  v.bind = read_joints(f.at("bind_local"));
  v.step = static_cast<float>(f.at("step").number_value());
  if (v.reject) {
    v.count = static_cast<int>(f.at("count").number_value());
    v.baseline = read_codes(f.at("baseline"));
    v.status = f.at("status").string_value();
    Record r;
    r.payload = from_hex(f.at("payload_hex").string_value());
    v.records.push_back(std::move(r));
    return v;
  }
  for (const Value& rv : f.at("records").list_value().values()) {
    const auto& rf = rv.struct_value().fields();
    Record r;
    r.baseline_ticks = static_cast<uint32_t>(rf.at("baseline_ticks").number_value());
    r.input = read_joints(rf.at("input"));
    r.payload = from_hex(rf.at("payload_hex").string_value());
    r.codes = read_codes(rf.at("codes"));
    r.decoded = read_joints(rf.at("decoded"));
    v.records.push_back(std::move(r));
  }
  return v;
}

TEST(JointsDeltaGolden, VectorsMatchTheCodecBothWays) {
  std::vector<Vector> vectors = make_vectors();
  if (std::getenv("GUFF_WRITE_WIRE_VECTORS") != nullptr) {
    std::filesystem::create_directories(delta_dir());
    for (Vector& v : vectors) {
      if (!v.reject) run_chain(v, true);
      std::ofstream(delta_dir() + "/" + v.name + ".json", std::ios::binary) << to_json(v);
    }
    std::printf("[ wrote %zu vectors to %s ]\n", vectors.size(), delta_dir().c_str());
  }
  std::set<std::string> files, names;
  for (const auto& e : std::filesystem::directory_iterator(delta_dir()))
    if (e.path().extension() == ".json") files.insert(e.path().stem().string());
  for (const Vector& v : vectors) names.insert(v.name);
  ASSERT_EQ(files, names) << "tests/data/wire/delta/ and make_vectors() differ: regenerate on purpose";
  for (const Vector& made : vectors) {
    Vector v = read_vector(delta_dir() + "/" + made.name + ".json");
    SCOPED_TRACE(v.name);
    EXPECT_EQ(v.note, made.note);
    if (v.reject) {
      EXPECT_EQ(hex(v.records[0].payload), hex(made.records[0].payload));
      std::vector<JointCode> out(static_cast<size_t>(v.count));
      float s = 0.0f;
      const JointsDecode d = decode_joint_codes(v.records[0].payload, v.baseline, v.step, out, s);
      EXPECT_EQ(std::string(status_name(d)), v.status);
      continue;
    }
    ASSERT_EQ(v.records.size(), made.records.size());
    for (size_t i = 0; i < v.records.size(); ++i)
      EXPECT_TRUE(same_bits(v.records[i].input, made.records[i].input)) << "record " << i << ": inputs changed";
    run_chain(v, false);
  }
}

}  // namespace
}  // namespace guff::net
