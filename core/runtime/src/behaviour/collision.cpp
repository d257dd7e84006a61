#include "guff/behaviour/collision.h"

#include <algorithm>
#include <cmath>

namespace guff::behaviour {

Obb make_obb(const Aabb& model_bounds, const Transform& world) {
  Obb box;
  box.rotation = world.rotation;
  if (model_bounds.empty()) {
    box.centre = world.translation;
    return box;
  }
  box.centre = transform_point(world, model_bounds.centre());
  box.half = 0.5f * model_bounds.size();
  return box;
}

float distance_squared(const Obb& box, const Vec3& p) {
  // In the box's frame the test is the axis-aligned one: clamp to the extents, measure the rest.
  const Vec3 local = rotate(glm::conjugate(box.rotation), p - box.centre);
  const Vec3 outside = glm::max(glm::abs(local) - box.half, Vec3(0.0f));
  return glm::dot(outside, outside);
}

bool intersects_sphere(const Obb& box, const Vec3& centre, float radius) {
  return distance_squared(box, centre) <= radius * radius;
}

bool intersects_ray(const Obb& box, const Vec3& origin, const Vec3& dir, float range, float* distance) {
  const float len = glm::length(dir);
  if (!(len > 0.0f)) return false;
  const Quat inv = glm::conjugate(box.rotation);
  const Vec3 o = rotate(inv, origin - box.centre);
  const Vec3 d = rotate(inv, dir / len);
  // Slabs (Moeller & Haines): the ray is inside the box for s in [near, far].
  float near = 0.0f, far = range;
  for (int i = 0; i < 3; ++i) {
    // Touching counts: the extent gets the float rounding of the rotation into the box's frame
    // (a few ulps), so a ray along a face or an edge of a turned box still grazes it.
    const float h = box.half[i] + 1e-5f * (1.0f + box.half[i] + std::fabs(o[i]));
    if (std::fabs(d[i]) < 1e-12f) {
      if (o[i] < -h || o[i] > h) return false;  // parallel and outside this slab
      continue;
    }
    const float inv_d = 1.0f / d[i];
    float s0 = (-h - o[i]) * inv_d;
    float s1 = (h - o[i]) * inv_d;
    if (s0 > s1) std::swap(s0, s1);
    near = std::max(near, s0);
    far = std::min(far, s1);
    if (near > far) return false;
  }
  if (distance != nullptr) *distance = near;
  return true;
}

}  // namespace guff::behaviour
