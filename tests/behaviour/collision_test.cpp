// OBB-sphere (detect) and OBB-ray (shot) tests: hits, misses, grazing contacts, inside.
#include <gtest/gtest.h>

#include <cmath>

#include "guff/behaviour/collision.h"
#include "support/synthetic.h"

namespace guff::test {
namespace {

using behaviour::intersects_ray;
using behaviour::intersects_sphere;

// A 2 x 4 x 6 box centred at (10, 0, 3), turned 90 degrees about Z (its X now along world Y).
behaviour::Obb turned_box() {
  const Aabb local{Vec3(-1.0f, -2.0f, 0.0f), Vec3(1.0f, 2.0f, 6.0f)};
  return behaviour::make_obb(local, Transform{Vec3(10.0f, 0.0f, 0.0f), axis_angle(Vec3(0, 0, 1), 1.5707963f)});
}

TEST(CollisionObb, FromBoundsAndTransform) {
  const auto box = turned_box();
  EXPECT_NEAR(box.centre.x, 10.0f, 1e-5f);
  EXPECT_NEAR(box.centre.z, 3.0f, 1e-5f);
  EXPECT_EQ(box.half, Vec3(1.0f, 2.0f, 3.0f));
}

TEST(CollisionSphere, HitsMissesGrazesAndInside) {
  const auto box = turned_box();
  // World extents after the turn: x in [8, 12] (local Y), y in [-1, 1] (local X), z in [0, 6].
  EXPECT_TRUE(intersects_sphere(box, Vec3(10.0f, 0.0f, 3.0f), 0.0f));    // centre, inside
  EXPECT_TRUE(intersects_sphere(box, Vec3(11.9f, 0.9f, 5.9f), 0.0f));    // inside near a corner
  EXPECT_TRUE(intersects_sphere(box, Vec3(10.0f, 3.0f, 3.0f), 2.0f));    // grazing the +y face
  EXPECT_FALSE(intersects_sphere(box, Vec3(10.0f, 3.0f, 3.0f), 1.99f));  // just short
  EXPECT_TRUE(intersects_sphere(box, Vec3(14.0f, 0.0f, 3.0f), 2.5f));    // overlaps the +x face
  EXPECT_FALSE(intersects_sphere(box, Vec3(14.0f, 0.0f, 3.0f), 1.5f));   // 2 units from the +x face
  // Corner region: distance to the corner (12, 1, 6) from (13, 2, 7) is sqrt(3).
  EXPECT_TRUE(intersects_sphere(box, Vec3(13.0f, 2.0f, 7.0f), 1.7321f));
  EXPECT_FALSE(intersects_sphere(box, Vec3(13.0f, 2.0f, 7.0f), 1.73f));
  EXPECT_NEAR(behaviour::distance_squared(box, Vec3(13.0f, 2.0f, 7.0f)), 3.0f, 1e-4f);
}

TEST(CollisionRay, HitsAtTheEntryDistance) {
  const auto box = turned_box();
  float s = 0.0f;
  ASSERT_TRUE(intersects_ray(box, Vec3(0.0f, 0.0f, 3.0f), Vec3(2.0f, 0.0f, 0.0f), 100.0f, &s));
  EXPECT_NEAR(s, 8.0f, 1e-3f);  // enters the x = 8 face; the direction is normalised
  ASSERT_TRUE(intersects_ray(box, Vec3(10.0f, -10.0f, 1.0f), Vec3(0.0f, 1.0f, 0.0f), 100.0f, &s));
  EXPECT_NEAR(s, 9.0f, 1e-3f);
}

TEST(CollisionRay, Misses) {
  const auto box = turned_box();
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 0.0f, 3.0f), Vec3(-1.0f, 0.0f, 0.0f), 100.0f));  // behind
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 0.0f, 7.0f), Vec3(1.0f, 0.0f, 0.0f), 100.0f));   // over it
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 1.5f, 3.0f), Vec3(1.0f, 0.0f, 0.0f), 100.0f));   // beside (y half 1)
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 0.0f, 3.0f), Vec3(1.0f, 0.0f, 0.0f), 7.9f));     // out of range
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 0.0f, 3.0f), Vec3(0.0f), 100.0f));               // no direction
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 0.0f, 3.0f), Vec3(1.0f, 0.3f, 0.0f), 100.0f));   // passes beside
}

TEST(CollisionRay, GrazingAndInside) {
  const auto box = turned_box();
  float s = -1.0f;
  // Along the top face (z = 6) and along an edge: touching counts.
  EXPECT_TRUE(intersects_ray(box, Vec3(0.0f, 0.0f, 6.0f), Vec3(1.0f, 0.0f, 0.0f), 100.0f));
  EXPECT_TRUE(intersects_ray(box, Vec3(0.0f, 1.0f, 6.0f), Vec3(1.0f, 0.0f, 0.0f), 100.0f));
  EXPECT_FALSE(intersects_ray(box, Vec3(0.0f, 1.0f, 6.01f), Vec3(1.0f, 0.0f, 0.0f), 100.0f));
  // From inside: hit at distance 0.
  ASSERT_TRUE(intersects_ray(box, Vec3(10.0f, 0.0f, 3.0f), Vec3(0.0f, 0.0f, 1.0f), 0.5f, &s));
  EXPECT_FLOAT_EQ(s, 0.0f);
  // Diagonal through a corner only.
  EXPECT_TRUE(intersects_ray(box, Vec3(11.0f, 2.0f, 3.0f), Vec3(1.0f, -1.0f, 0.0f), 100.0f));
}

}  // namespace
}  // namespace guff::test
