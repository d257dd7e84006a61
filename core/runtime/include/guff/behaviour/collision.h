#pragma once
// The FSM's collision tests (paper section 5, after Moeller & Haines, "Real-Time Rendering"):
// an oriented bounding box of the character against a sphere around an enemy (detect) and
// against a ray (shot). Pure functions on values; touching counts as a hit.

#include "guff/base/math.h"

namespace guff::behaviour {

// A box: centre, orientation (its local axes are rotate(rotation, X/Y/Z)) and half extents >= 0.
struct Obb {
  Vec3 centre{0.0f};
  Quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
  Vec3 half{0.0f};
};

// The world OBB of model-space bounds seen through a character's world transform. An empty box
// gives a degenerate OBB at the transform's origin.
Obb make_obb(const Aabb& model_bounds, const Transform& world);

// Squared distance from p to the box (0 inside).
float distance_squared(const Obb& box, const Vec3& p);
// The sphere (centre, radius >= 0) touches or overlaps the box.
bool intersects_sphere(const Obb& box, const Vec3& centre, float radius);

// Slab test of the ray origin + s * dir, 0 <= s <= range (in units of |dir|'s normalised
// direction: dir is normalised first). A ray starting inside hits at 0. False for a zero
// direction. `distance` receives the entry distance when it hits.
bool intersects_ray(const Obb& box, const Vec3& origin, const Vec3& dir, float range, float* distance = nullptr);

}  // namespace guff::behaviour
