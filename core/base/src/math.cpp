#include "guff/base/math.h"

#include <algorithm>

namespace guff {
namespace {
double dot4(const Quat& a, const Quat& b) {
  return static_cast<double>(a.w) * b.w + static_cast<double>(a.x) * b.x + static_cast<double>(a.y) * b.y +
         static_cast<double>(a.z) * b.z;
}
}  // namespace

Quat slerp_reference(const Quat& a, const Quat& b, double t) {
  double dot = dot4(a, b);
  double s = 1.0;
  if (dot < 0.0) {
    dot = -dot;
    s = -1.0;
  }
  dot = std::min(dot, 1.0);
  const double angle = std::acos(dot);
  double wa, wb;
  if (angle < 1e-9) {
    wa = 1.0 - t;
    wb = t;
  } else {
    const double sn = std::sin(angle);
    wa = std::sin((1.0 - t) * angle) / sn;
    wb = std::sin(t * angle) / sn;
  }
  wb *= s;
  const auto mix = [&](float x, float y) {
    return static_cast<float>(wa * static_cast<double>(x) + wb * static_cast<double>(y));
  };
  return Quat(mix(a.w, b.w), mix(a.x, b.x), mix(a.y, b.y), mix(a.z, b.z));
}

float rotation_angle_between(const Quat& a, const Quat& b) {
  // With b on a's side (a.b >= 0) and h the 4-D angle between them, |a - b| = 2 sin(h/2) and
  // |a + b| = 2 cos(h/2); the rotation angle is 2h. atan2 keeps full precision for tiny angles,
  // where acos(a.b) loses half the digits.
  const double s = dot4(a, b) < 0.0 ? -1.0 : 1.0;
  double diff = 0.0, sum = 0.0;
  const float ca[4] = {a.w, a.x, a.y, a.z}, cb[4] = {b.w, b.x, b.y, b.z};
  for (int i = 0; i < 4; ++i) {
    const double x = static_cast<double>(ca[i]), y = s * static_cast<double>(cb[i]);
    diff += (x - y) * (x - y);
    sum += (x + y) * (x + y);
  }
  return static_cast<float>(4.0 * std::atan2(std::sqrt(diff), std::sqrt(sum)));
}

}  // namespace guff
