#pragma once
// Guff's math conventions, written once. Everything in core follows them.
//
// * Space: MD5 model space. Right-handed, Z up, X forward (Doom 3's convention). Units are the
//   file's units (Doom 3 uses inches; the built-in soldier uses the same scale: ~72 units tall).
// * Vectors are column vectors; a rotation matrix multiplies on the left: v' = R v.
// * Quaternions are Hamilton quaternions (i j = k) rotating by v' = q v q^-1, stored as glm::quat
//   (memory order x, y, z, w; the glm::quat constructor takes (w, x, y, z)). Print and serialise
//   them as (x, y, z, w).
// * MD5 files store only (x, y, z). Doom recovers w = +sqrt(|1 - x^2 - y^2 - z^2|) and then uses the
//   transposed matrix, which is the Hamilton rotation of the quaternion with w NEGATIVE. Guff
//   therefore reads a file quaternion as (x, y, z, -sqrt(|1 - x^2 - y^2 - z^2|)) and, when writing,
//   flips q to -q whenever w > 0 so the stored x y z round-trip. See quat_from_md5 / md5_from_quat.
// * A joint transform is rotation then translation: p' = r p + t (no scale: MD5 has none).
//   Composition parent * child: r = rp * rc, t = tp + rp * tc.
// * Interpolation: translations lerp, rotations slerp along the shortest path (the target is
//   negated when the 4D dot product is negative).

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>

namespace guff {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Quat = glm::quat;

// A rigid transform: rotation then translation.
struct Transform {
  Vec3 translation{0.0f};
  Quat rotation{1.0f, 0.0f, 0.0f, 0.0f};  // identity (w, x, y, z constructor)
};

// Doom's w-recovery rule turned into a Hamilton quaternion (see the header comment). Every
// quaternion Guff reads from a file (bind pose, baseframe, keyframes) comes from here, so the
// joints it reports and the vertices it skins from them agree.
// * w is computed in double: the squares of floats are exact there, so 1 - x^2 - y^2 - z^2 keeps
//   its digits when it is tiny (float arithmetic can turn 1 + 1e-7 into exactly 1 and w into 0)
//   and the result does not depend on how the compiler orders or fuses the operations.
// * x^2 + y^2 + z^2 = s <= 1: (x, y, z, w) is a unit quaternion and x y z are kept bit for bit.
// * s > 1 (rounded exports: Bob.md5mesh has six such joints): Doom's |.| gives w^2 = s - 1 and a
//   quaternion of squared length 2s - 1. It is divided by its length, which keeps the rotation
//   v -> q v q^-1 and Doom's rule (w'^2 = |1 - x'^2 - y'^2 - z'^2| still holds), and makes it unit,
//   as every formula downstream assumes (rotate(), the joint matrices, slerp, the wire codecs).
//   Without it a joint with s = 1 + d skins its vertices through a matrix that is not a rotation
//   (off by up to 4d times the distance from the joint), unlike any reading of the reported joint.
inline Quat quat_from_md5(Vec3 xyz) {
  const double x = xyz.x, y = xyz.y, z = xyz.z;
  const double s = x * x + y * y + z * z;
  const double w = -std::sqrt(std::fabs(1.0 - s));
  if (s <= 1.0) return Quat(static_cast<float>(w), xyz.x, xyz.y, xyz.z);
  const double inv = 1.0 / std::sqrt(2.0 * s - 1.0);
  return Quat(static_cast<float>(w * inv), static_cast<float>(x * inv), static_cast<float>(y * inv),
              static_cast<float>(z * inv));
}

// The (x, y, z) to write to an MD5 file for q: the representative of {q, -q} with w <= 0.
inline Vec3 md5_from_quat(Quat q) {
  if (q.w > 0.0f) q = -q;
  return Vec3(q.x, q.y, q.z);
}

// Rotates v by the unit quaternion q (q v q^-1), the cheap form: v + 2w(u x v) + 2u x (u x v).
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u(q.x, q.y, q.z);
  const Vec3 c = glm::cross(u, v);
  return v + 2.0f * (q.w * c + glm::cross(u, c));
}

inline Transform compose(const Transform& parent, const Transform& child) {
  return Transform{parent.translation + rotate(parent.rotation, child.translation), parent.rotation * child.rotation};
}

inline Transform inverse(const Transform& x) {
  const Quat ri = glm::conjugate(x.rotation);
  return Transform{-rotate(ri, x.translation), ri};
}

inline Vec3 transform_point(const Transform& x, const Vec3& p) { return x.translation + rotate(x.rotation, p); }

// Shortest-path slerp without trigonometry: sin(t a)/sin(a) as a polynomial in cos(a) - 1
// (after D. Eberly, "A Fast and Accurate Algorithm for Computing SLERP", 2011). Writing
// x = cos(a), the function f_t(x) = sin(t a)/sin(a) has the series sum_i c_i (x - 1)^i with
// c_0 = t and c_i = c_{i-1} (t^2 - i^2) / (i (2i + 1)), i.e. a nested product of factors
// (1 + (u_i t^2 - v_i)(x - 1)), u_i = 1/(i(2i+1)), v_i = i/(2i+1). Twelve terms, the last scaled by
// 1.892 (found by a search minimising the worst error over x in [0, 1], t in [0, 1]; the shortest
// path keeps x there): the weights are within 8e-7 of sin(t a)/sin(a) everywhere, float precision.
// (Eight terms, as in Eberly's paper, leave 2e-5 near 180-degree rotations.) Tested against the
// trigonometric form in tests/core/math_test.cpp. t in [0, 1].
namespace detail {
struct SlerpCoefficients {
  static constexpr int kTerms = 12;
  float u[kTerms];
  float v[kTerms];
  constexpr SlerpCoefficients() : u(), v() {
    for (int i = 1; i <= kTerms; ++i) {
      const float fi = static_cast<float>(i);
      u[i - 1] = 1.0f / (fi * (2.0f * fi + 1.0f));
      v[i - 1] = fi / (2.0f * fi + 1.0f);
    }
    u[kTerms - 1] *= 1.892f;
    v[kTerms - 1] *= 1.892f;
  }
};
inline constexpr SlerpCoefficients kSlerp{};
}  // namespace detail

inline Quat slerp(const Quat& a, const Quat& b, float t) {
  float x = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
  const float sign = x < 0.0f ? -1.0f : 1.0f;
  x *= sign;
  const float xm1 = x - 1.0f;
  const float d = 1.0f - t;
  const float t2 = t * t;
  const float d2 = d * d;
  float ft = 1.0f;
  float fd = 1.0f;
  for (int i = detail::SlerpCoefficients::kTerms - 1; i >= 0; --i) {
    ft = 1.0f + (detail::kSlerp.u[i] * t2 - detail::kSlerp.v[i]) * xm1 * ft;
    fd = 1.0f + (detail::kSlerp.u[i] * d2 - detail::kSlerp.v[i]) * xm1 * fd;
  }
  const float wa = d * fd;
  const float wb = t * ft * sign;
  return Quat(wa * a.w + wb * b.w, wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z);
}

// The textbook trigonometric slerp (shortest path), in double precision. Reference for tests.
Quat slerp_reference(const Quat& a, const Quat& b, double t);

// Angle in radians between the rotations of two unit quaternions (q and -q are the same rotation).
float rotation_angle_between(const Quat& a, const Quat& b);

// An axis-aligned box. An empty box has min > max.
struct Aabb {
  Vec3 min{INFINITY};
  Vec3 max{-INFINITY};

  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  void add(const Vec3& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
  void add(const Aabb& b) {
    min = glm::min(min, b.min);
    max = glm::max(max, b.max);
  }
  Vec3 centre() const { return 0.5f * (min + max); }
  Vec3 size() const { return max - min; }
};

}  // namespace guff
