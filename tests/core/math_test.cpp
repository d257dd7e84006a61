#include "guff/base/math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace guff {
namespace {

Quat random_unit(std::mt19937& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  return glm::normalize(Quat(n(rng), n(rng), n(rng), n(rng)));
}

TEST(MathQuat, Md5RecoveryTakesNegativeWAndAbsoluteValue) {
  const Quat q = quat_from_md5(Vec3(0.0f, 0.0f, 0.0f));
  EXPECT_FLOAT_EQ(q.w, -1.0f);
  // x^2 + y^2 + z^2 slightly above 1 (as in Bob.md5mesh): Doom takes |.|, no NaN.
  const Quat over = quat_from_md5(Vec3(0.6f, 0.6f, 0.5291f));
  EXPECT_FALSE(std::isnan(over.w));
  EXPECT_LE(over.w, 0.0f);
  // The rule on the stored floats, exactly (in double): w is that to float rounding. (This compared
  // with a float evaluation of the rule within 1e-6; the float cancellation in 1 - s was off by
  // 2.4e-6, so the reference is now exact and the bound 200 times tighter.)
  const double x = 0.6f, z = 0.5291f;
  const double t = 1.0 - (x * x + x * x + z * z);
  EXPECT_NEAR(over.w, -std::sqrt(std::fabs(t)), 5e-9);
}

TEST(MathQuat, Md5RoundTripKeepsTheRotation) {
  std::mt19937 rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Quat q = random_unit(rng);
    const Quat back = quat_from_md5(md5_from_quat(q));
    // w comes back from sqrt(1 - x^2 - y^2 - z^2), which loses digits when |w| is small.
    EXPECT_LT(rotation_angle_between(q, back), 1e-3f) << i;
    EXPECT_LE(back.w, 0.0f);
  }
}

TEST(MathQuat, RotateMatchesGlm) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200; ++i) {
    const Quat q = random_unit(rng);
    const Vec3 v(1.5f, -2.0f, 0.25f);
    const Vec3 a = rotate(q, v);
    const Vec3 b = q * v;  // glm's q v q^-1
    EXPECT_NEAR(glm::length(a - b), 0.0f, 1e-5f);
  }
}

TEST(MathQuat, RotationAboutZByNinetyDegreesTakesXToY) {
  const float h = std::sqrt(0.5f);
  const Vec3 r = rotate(Quat(h, 0.0f, 0.0f, h), Vec3(1, 0, 0));
  EXPECT_NEAR(r.x, 0.0f, 1e-6f);
  EXPECT_NEAR(r.y, 1.0f, 1e-6f);
}

TEST(MathTransform, ComposeAndInverse) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Transform a{Vec3(1, 2, 3), random_unit(rng)};
    const Transform b{Vec3(-4, 0.5f, 2), random_unit(rng)};
    const Vec3 p(0.3f, -0.7f, 5.0f);
    const Vec3 direct = transform_point(a, transform_point(b, p));
    EXPECT_NEAR(glm::length(transform_point(compose(a, b), p) - direct), 0.0f, 1e-4f);
    const Transform id = compose(inverse(a), a);
    EXPECT_NEAR(glm::length(id.translation), 0.0f, 1e-5f);
    EXPECT_LT(rotation_angle_between(id.rotation, Quat(1, 0, 0, 0)), 1e-5f);
  }
}

TEST(MathSlerp, MatchesTrigonometricSlerpEverywhereOnTheShortestPath) {
  std::mt19937 rng(4);
  float worst = 0.0f;
  for (int i = 0; i < 20000; ++i) {
    const Quat a = random_unit(rng);
    const Quat b = random_unit(rng);
    const float t = static_cast<float>(i % 101) / 100.0f;
    const Quat fast = slerp(a, b, t);
    const Quat ref = slerp_reference(a, b, t);
    worst = std::max(worst, std::fabs(fast.w - ref.w) + std::fabs(fast.x - ref.x) + std::fabs(fast.y - ref.y) +
                                std::fabs(fast.z - ref.z));
  }
  EXPECT_LT(worst, 4e-6f);
}

TEST(MathSlerp, EndpointsShortestPathAndUnitLength) {
  std::mt19937 rng(5);
  for (int i = 0; i < 1000; ++i) {
    const Quat a = random_unit(rng);
    Quat b = random_unit(rng);
    if (glm::dot(a, b) > 0.0f) b = -b;  // force the long way round in the input
    const Quat s0 = slerp(a, b, 0.0f), s1 = slerp(a, b, 1.0f), sh = slerp(a, b, 0.5f);
    EXPECT_LT(rotation_angle_between(s0, a), 1e-5f);
    EXPECT_LT(rotation_angle_between(s1, b), 1e-5f);
    EXPECT_NEAR(glm::length(sh), 1.0f, 1e-5f);
    // Shortest path: the midpoint is half the angle from each end.
    const float total = rotation_angle_between(a, b);
    EXPECT_NEAR(rotation_angle_between(a, sh), 0.5f * total, 2e-3f);
    EXPECT_LE(total, 3.1416f);
  }
}

TEST(MathSlerp, ConstantAngularVelocity) {
  const float h = std::sqrt(0.5f);
  const Quat a(1, 0, 0, 0), b(h, 0, 0, h);  // 0 and 90 degrees about Z
  for (int i = 0; i <= 10; ++i) {
    const float t = static_cast<float>(i) / 10.0f;
    EXPECT_NEAR(rotation_angle_between(a, slerp(a, b, t)), t * 1.5707963f, 2e-4f) << t;
  }
}

TEST(MathAabb, EmptyAddAndCentre) {
  Aabb b;
  EXPECT_TRUE(b.empty());
  b.add(Vec3(-1, 2, 3));
  b.add(Vec3(3, -2, 5));
  EXPECT_FALSE(b.empty());
  EXPECT_EQ(b.centre(), Vec3(1, 0, 4));
  EXPECT_EQ(b.size(), Vec3(4, 4, 2));
}

}  // namespace
}  // namespace guff
