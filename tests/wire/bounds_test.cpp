// The documented error bounds of the quantized pose formats (docs/wire-format.md "Error bounds",
// the constants in guff/wire/pose_codec.h), measured on every clip of the sample soldier, of Bob and
// on BoarMan's bind pose (../shared/data/md5; skipped with a message when absent): every keyframe
// and three in-between positions per segment. Each check prints the worst measured error against
// the bound; a failure names the model, clip, position and joint (or vertex).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "guff/jobs/jobs.h"
#include "guff/rig/model.h"
#include "guff/sample/soldier.h"
#include "guff/wire/pose_codec.h"
#include "support/test_support.h"

namespace guff::net {
namespace {

struct Asset {
  std::string name;
  Model model;
  std::vector<std::shared_ptr<const Clip>> clips;  // empty: the bind pose only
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

// One pose to check: a label for messages and the parent-relative joints.
struct Sample {
  std::string label;
  std::vector<Transform> local;
};

std::vector<Sample> samples(const Asset& a) {
  std::vector<Sample> out;
  const auto bind = a.model.skeleton->bind_local();
  if (a.clips.empty()) out.push_back({a.name + " bind pose", {bind.begin(), bind.end()}});
  for (const auto& clip : a.clips) {
    for (float p = 0.0f; p <= clip->last_position(); p += 0.25f) {
      Sample s{a.name + " clip " + clip->name() + " position " + std::to_string(p),
               std::vector<Transform>(size_t(clip->num_joints()))};
      SampleJob job;
      job.clip = clip.get();
      job.position = p;
      job.output = s.local;
      EXPECT_TRUE(job.run());
      out.push_back(std::move(s));
    }
  }
  return out;
}

void check_joints(const Asset& a) {
  const auto bind = a.model.skeleton->bind_local();
  const auto& names = a.model.skeleton->names();
  float worst_angle = 0.0f, worst_t_ratio = 0.0f, worst_unsent = 0.0f;
  size_t poses = 0;
  for (const Sample& s : samples(a)) {
    ++poses;
    std::string bytes;
    encode_joints_quantized(s.local, bind, bytes);
    std::vector<Transform> out(s.local.size());
    ASSERT_TRUE(decode_joints_quantized(bytes, bind, out)) << s.label;
    float range = 0.0f;
    std::memcpy(&range, bytes.data() + 2, 4);
    const double t_bound = static_cast<double>(range) * static_cast<double>(kTranslationErrorOfRange);
    for (size_t j = 0; j < out.size(); ++j) {
      const float angle = rotation_angle_between(out[j].rotation, s.local[j].rotation);
      worst_angle = std::max(worst_angle, angle);
      EXPECT_LE(angle, kMaxRotationError) << s.label << " joint " << j << " " << names[j];
      const bool sent =
          glm::any(glm::greaterThan(glm::abs(s.local[j].translation - bind[j].translation), Vec3(kStaticTolerance)));
      for (int c = 0; c < 3; ++c) {
        const double e = std::fabs(static_cast<double>(out[j].translation[c]) - s.local[j].translation[c]);
        if (sent) {
          worst_t_ratio = std::max(worst_t_ratio, static_cast<float>(e / static_cast<double>(range)));
          EXPECT_LE(e, t_bound) << s.label << " joint " << j << " " << names[j] << " component " << c << " R " << range;
        } else {
          worst_unsent = std::max(worst_unsent, static_cast<float>(e));
          EXPECT_LE(e, kStaticTolerance) << s.label << " joint " << j << " " << names[j] << " (not sent)";
        }
      }
    }
  }
  std::printf(
      "[ %s: %zu poses; rotation max %.5f rad (%.3f deg), bound %.5f rad (%.3f deg); sent translation max "
      "%.4f x R/65535, bound %.4f x R/65535; unsent max %.2g, bound %.2g ]\n",
      a.name.c_str(), poses, double(worst_angle), double(worst_angle) * 57.2957795, double(kMaxRotationError),
      double(kMaxRotationError) * 57.2957795, double(worst_t_ratio) * 65535.0,
      double(kTranslationErrorOfRange) * 65535.0, double(worst_unsent), double(kStaticTolerance));
}

void check_vertices(const Asset& a) {
  const Mesh& mesh = *a.model.mesh;
  const Skeleton& sk = *a.model.skeleton;
  std::vector<Transform> model(size_t(sk.num_joints()));
  std::vector<JointMatrix> palette(model.size());
  std::vector<Vec3> positions(size_t(mesh.num_vertices())), decoded(positions.size());
  double worst_ratio = 0.0;  // measured error / bound
  size_t poses = 0;
  for (const Sample& s : samples(a)) {
    ++poses;
    LocalToModelJob l2m;
    l2m.skeleton = &sk;
    l2m.local = s.local;
    l2m.model = model;
    ASSERT_TRUE(l2m.run());
    SkinJob skin;
    skin.mesh = &mesh;
    skin.model = model;
    skin.palette = palette;
    skin.positions = positions;
    ASSERT_TRUE(skin.run());
    std::string bytes;
    encode_vertices_q16(positions, bytes);
    ASSERT_TRUE(decode_vertices_q16(bytes, decoded)) << s.label;
    Aabb box;
    for (const Vec3& p : positions) box.add(p);
    for (size_t v = 0; v < positions.size(); ++v)
      for (int c = 0; c < 3; ++c) {
        const double bound = vertex_q16_error_bound(box.min[c], box.max[c]);
        const double e = std::fabs(static_cast<double>(decoded[v][c]) - positions[v][c]);
        worst_ratio = std::max(worst_ratio, bound > 0.0 ? e / bound : (e > 0.0 ? INFINITY : 0.0));
        ASSERT_LE(e, bound) << s.label << " vertex " << v << " component " << c;
      }
  }
  std::printf("[ %s: %zu poses x %d vertices; q16 max error %.4f of the bound ]\n", a.name.c_str(), poses,
              mesh.num_vertices(), worst_ratio);
}

TEST(WireBounds, SoldierEveryClipJoints) { check_joints(soldier()); }
TEST(WireBounds, SoldierEveryClipVerticesQ16) { check_vertices(soldier()); }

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

TEST(WireBounds, BobAndBoarManJointsAndVerticesQ16) {
  GUFF_REQUIRE_MD5_DATA();
  for (const auto& [mesh, anim] :
       {std::pair<std::string, std::string>{"Bob.md5mesh", "Bob.md5anim"}, {"BoarMan.md5mesh", ""}}) {
    SCOPED_TRACE(mesh);
    const Asset a = real_asset(mesh, anim);
    ASSERT_TRUE(a.model.skeleton && a.model.mesh);
    check_joints(a);
    check_vertices(a);
  }
}

// Rotations anywhere on the sphere, and where the first-order worst cases lie (a largest component
// of 1/sqrt2 with another equal to it; all four equal): the bound is for every rotation, not just
// those the clips happen to use.
TEST(WireBounds, RandomAndWorstCaseRotations) {
  std::mt19937 rng(20240611u);
  std::normal_distribution<float> g(0.0f, 1.0f);
  const std::vector<Transform> bind(1);
  std::vector<Transform> in(1), out(1);
  float worst = 0.0f;
  for (int i = 0; i < 300000; ++i) {
    Quat r(g(rng), g(rng), g(rng), g(rng));
    if (i % 3 == 1) r = Quat(0.70710678f, 0.70710678f, 0.0f, 0.0f) + 0.01f * r;
    if (i % 3 == 2) r = Quat(0.5f, -0.5f, 0.5f, 0.5f) + 0.01f * r;
    in[0].rotation = glm::normalize(r);
    std::string bytes;
    encode_joints_quantized(in, bind, bytes);
    ASSERT_TRUE(decode_joints_quantized(bytes, bind, out));
    const float angle = rotation_angle_between(out[0].rotation, in[0].rotation);
    worst = std::max(worst, angle);
    ASSERT_LE(angle, kMaxRotationError) << "rotation " << in[0].rotation.x << " " << in[0].rotation.y << " "
                                        << in[0].rotation.z << " " << in[0].rotation.w;
  }
  std::printf("[ 300000 rotations: max %.5f rad (%.3f deg), bound %.5f rad ]\n", double(worst),
              double(worst) * 57.2957795, double(kMaxRotationError));
}

// Translations anywhere in [-R, R] for ranges from tiny to large: the bound holds with the float32
// rounding of the decoder included.
TEST(WireBounds, RandomTranslations) {
  std::mt19937 rng(7u);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const std::vector<Transform> bind;  // no bind pose: every translation is sent
  std::vector<Transform> in(2), out(2);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const float range = std::ldexp(1.0f + 0.5f * (u(rng) + 1.0f), (i % 40) - 20);
    in[0].translation = Vec3(range, 0.0f, 0.0f);  // sets R
    in[1].translation = Vec3(u(rng), u(rng), u(rng)) * range;
    std::string bytes;
    encode_joints_quantized(in, bind, bytes);
    ASSERT_TRUE(decode_joints_quantized(bytes, bind, out));
    for (size_t j = 0; j < 2; ++j)
      for (int c = 0; c < 3; ++c) {
        const double e = std::fabs(double(out[j].translation[c]) - in[j].translation[c]);
        worst = std::max(worst, e / range * 65535.0);
        ASSERT_LE(e, double(range) * double(kTranslationErrorOfRange))
            << "R " << range << " value " << in[j].translation[c];
      }
  }
  std::printf("[ random translations: max %.5f x R/65535, bound %.5f ]\n", worst,
              double(kTranslationErrorOfRange) * 65535.0);
}

}  // namespace
}  // namespace guff::net
