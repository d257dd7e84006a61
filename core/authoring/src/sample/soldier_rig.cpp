// The soldier's skeleton and the deterministic math the whole generator uses.
//
// Joint frames follow the usual rigging habit: a joint's local +X runs along its bone (towards the
// child it aims at) and local +Z is the chosen "up" hint made perpendicular. That gives real,
// varied bind-pose quaternions, like an exported character, instead of identity everywhere.

#include "fp_strict.h"  // first: see there

#include <algorithm>
#include <cassert>
#include <cmath>

#include "soldier_internal.h"

namespace guff::sample::detail {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
}  // namespace

double det_sin(double x) {
  // Reduce to [-pi, pi] and then to [-pi/2, pi/2] (sin(pi - x) = sin(x)); a Taylor series to x^21
  // is then accurate to ~1e-16, far below float precision.
  x -= kTwoPi * std::floor(x / kTwoPi + 0.5);
  if (x > 0.5 * kPi) x = kPi - x;
  if (x < -0.5 * kPi) x = -kPi - x;
  const double x2 = x * x;
  double term = x;
  double sum = x;
  for (int k = 1; k <= 10; ++k) {
    term *= -x2 / static_cast<double>((2 * k) * (2 * k + 1));
    sum += term;
  }
  return sum;
}

double det_cos(double x) { return det_sin(x + 0.5 * kPi); }

double det_exp(double x) {
  // exp(x) = exp(x / 2^k)^(2^k): the series converges fast for the small argument, and squaring
  // is plain multiplication. Used only for modest |x| (< 40).
  int k = 0;
  while (std::fabs(x) > 0.125 && k < 16) {
    x *= 0.5;
    ++k;
  }
  double term = 1.0;
  double sum = 1.0;
  for (int n = 1; n <= 12; ++n) {
    term *= x / static_cast<double>(n);
    sum += term;
  }
  for (int i = 0; i < k; ++i) sum *= sum;
  return sum;
}

float radians(float degrees) { return static_cast<float>(static_cast<double>(degrees) * (kPi / 180.0)); }

Quat axis_angle(const Vec3& axis, float degrees) {
  const double half = static_cast<double>(radians(degrees)) * 0.5;
  const float s = static_cast<float>(det_sin(half));
  const float c = static_cast<float>(det_cos(half));
  const Vec3 a = glm::normalize(axis);
  return Quat(c, s * a.x, s * a.y, s * a.z);
}

Quat nlerp(const Quat& a, const Quat& b, float t) {
  const float d = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
  const Quat bb = d < 0.0f ? -b : b;
  return glm::normalize(Quat((1.0f - t) * a.w + t * bb.w, (1.0f - t) * a.x + t * bb.x, (1.0f - t) * a.y + t * bb.y,
                             (1.0f - t) * a.z + t * bb.z));
}

float smoothstep(float edge0, float edge1, float x) {
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

int Rig::at(std::string_view name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  assert(false && "unknown soldier joint");
  return 0;
}

namespace {

// Rotation whose columns are the orthonormal frame (x along aim, z from the up hint).
Quat frame_rotation(Vec3 aim, Vec3 up) {
  const Vec3 x = glm::normalize(aim);
  const Vec3 z = glm::normalize(up - glm::dot(up, x) * x);
  const Vec3 y = glm::cross(z, x);
  // Shepperd's method on the matrix [x y z] (columns), branch on the largest diagonal term.
  const float m00 = x.x, m11 = y.y, m22 = z.z;
  const float trace = m00 + m11 + m22;
  Quat q;
  if (trace > 0.0f) {
    const float s = std::sqrt(trace + 1.0f) * 2.0f;
    q = Quat(0.25f * s, (y.z - z.y) / s, (z.x - x.z) / s, (x.y - y.x) / s);
  } else if (m00 > m11 && m00 > m22) {
    const float s = std::sqrt(1.0f + m00 - m11 - m22) * 2.0f;
    q = Quat((y.z - z.y) / s, 0.25f * s, (y.x + x.y) / s, (z.x + x.z) / s);
  } else if (m11 > m22) {
    const float s = std::sqrt(1.0f + m11 - m00 - m22) * 2.0f;
    q = Quat((z.x - x.z) / s, (y.x + x.y) / s, 0.25f * s, (z.y + y.z) / s);
  } else {
    const float s = std::sqrt(1.0f + m22 - m00 - m11) * 2.0f;
    q = Quat((x.y - y.x) / s, (z.x + x.z) / s, (z.y + y.z) / s, 0.25f * s);
  }
  return glm::normalize(q);
}

class RigBuilder {
 public:
  int add(const std::string& name, int parent, Vec3 pos, Vec3 tip, Vec3 up) {
    return add_aimed(name, parent, pos, tip - pos, up, tip);
  }
  // For joints whose bone direction is not towards a point (props, eyes): aim given explicitly.
  int add_aimed(const std::string& name, int parent, Vec3 pos, Vec3 aim, Vec3 up, Vec3 tip) {
    assert(parent < static_cast<int>(rig_.joints.size()));
    RigJoint j;
    j.name = name;
    j.parent = parent;
    j.tip = tip;
    j.stored_orientation = md5_from_quat(frame_rotation(aim, up));
    // What a reader gets back from the file: the same position, w recovered from x y z.
    j.bind = Transform{pos, quat_from_md5(j.stored_orientation)};
    j.local = parent < 0 ? j.bind : compose(inverse(rig_.joints[static_cast<size_t>(parent)].bind), j.bind);
    rig_.joints.push_back(std::move(j));
    return static_cast<int>(rig_.joints.size()) - 1;
  }
  Rig take() { return std::move(rig_); }

 private:
  Rig rig_;
};

const Vec3 kX(1.0f, 0.0f, 0.0f);
const Vec3 kZ(0.0f, 0.0f, 1.0f);

// Side-dependent helpers: the tables are written for the left side (+Y) and mirrored.
Vec3 side(Vec3 v, float s) { return Vec3(v.x, s * v.y, v.z); }

void add_leg(RigBuilder& b, int pelvis, const std::string& sfx, float s) {
  const Vec3 hip = side({0.0f, 4.0f, 36.5f}, s);
  const Vec3 knee = side({0.7f, 4.3f, 20.0f}, s);
  const Vec3 ankle = side({-0.4f, 4.5f, 3.8f}, s);
  const Vec3 ball = side({4.6f, 4.6f, 1.1f}, s);
  const Vec3 toe_end = side({8.2f, 4.6f, 1.0f}, s);
  const int thigh = b.add("thigh" + sfx, pelvis, hip, knee, kX);
  const int shin = b.add("shin" + sfx, thigh, knee, ankle, kX);
  const int foot = b.add("foot" + sfx, shin, ankle, ball, kZ);
  b.add("toe" + sfx, foot, ball, toe_end, kZ);
  b.add_aimed("knee_pad" + sfx, shin, knee + Vec3(2.0f, 0.0f, 0.2f), kX, kZ, knee + Vec3(2.6f, 0.0f, 0.2f));
}

int add_arm(RigBuilder& b, int chest, const std::string& sfx, float s) {
  const Vec3 clav = side({0.8f, 1.2f, 57.8f}, s);
  const Vec3 shoulder = side({0.0f, 7.2f, 57.0f}, s);
  const Vec3 elbow = side({0.4f, 9.4f, 45.6f}, s);
  const Vec3 wrist = side({0.9f, 10.6f, 34.8f}, s);
  const Vec3 knuckle = side({1.0f, 10.8f, 31.2f}, s);
  const int clavicle = b.add("clavicle" + sfx, chest, clav, shoulder, kZ);
  const int upper = b.add("upperarm" + sfx, clavicle, shoulder, elbow, kX);
  b.add("upperarm_twist" + sfx, upper, 0.5f * (shoulder + elbow), elbow, kX);
  b.add_aimed("shoulder_pad" + sfx, upper, shoulder + Vec3(0.0f, s * 0.6f, 1.6f), side({0.0f, 1.0f, 0.0f}, s), kZ,
              shoulder + Vec3(0.0f, s * 2.0f, 1.6f));
  const int fore = b.add("forearm" + sfx, upper, elbow, wrist, kX);
  b.add("forearm_twist" + sfx, fore, 0.5f * (elbow + wrist), wrist, kX);
  const int hand = b.add("hand" + sfx, fore, wrist, knuckle, kX);

  struct Finger {
    const char* name;
    Vec3 base;
    Vec3 dir;
    float len[3];
    Vec3 up;
  };
  const Finger fingers[] = {
      {"thumb", {2.0f, 10.0f, 33.8f}, {0.55f, -0.35f, -0.75f}, {1.5f, 1.2f, 1.0f}, kZ},
      {"index", {2.2f, 10.8f, 31.4f}, {0.12f, 0.02f, -1.0f}, {1.7f, 1.1f, 0.9f}, kX},
      {"middle", {1.0f, 10.9f, 31.2f}, {0.0f, 0.02f, -1.0f}, {1.9f, 1.2f, 0.9f}, kX},
      {"ring", {-0.2f, 10.8f, 31.4f}, {-0.1f, 0.02f, -1.0f}, {1.8f, 1.1f, 0.9f}, kX},
      {"pinky", {-1.3f, 10.6f, 31.9f}, {-0.2f, 0.0f, -1.0f}, {1.4f, 0.9f, 0.8f}, kX},
  };
  for (const Finger& f : fingers) {
    const Vec3 dir = side(glm::normalize(f.dir), s);
    Vec3 p = side(f.base, s);
    int parent = hand;
    for (int seg = 0; seg < 3; ++seg) {
      const Vec3 next = p + f.len[seg] * dir;
      parent = b.add(std::string(f.name) + std::to_string(seg + 1) + sfx, parent, p, next, f.up);
      p = next;
    }
  }
  return hand;
}

}  // namespace

Rig build_rig() {
  RigBuilder b;
  const int origin = b.add_aimed("origin", -1, Vec3(0.0f), kX, kZ, Vec3(0.0f));
  const int pelvis = b.add("pelvis", origin, {0.0f, 0.0f, 38.0f}, {0.0f, 0.0f, 42.5f}, kX);
  add_leg(b, pelvis, "_l", 1.0f);
  add_leg(b, pelvis, "_r", -1.0f);
  b.add_aimed("holster", pelvis, {0.8f, -8.4f, 33.5f}, -kZ, kX, {0.8f, -8.4f, 28.5f});
  b.add_aimed("canteen", pelvis, {-5.2f, 6.0f, 34.5f}, kX, kZ, {-5.2f, 6.0f, 34.5f});
  const int spine1 = b.add("spine1", pelvis, {0.0f, 0.0f, 42.5f}, {0.3f, 0.0f, 47.0f}, kX);
  b.add_aimed("pouch_l", spine1, {5.0f, 3.0f, 42.5f}, kX, kZ, {5.0f, 3.0f, 42.5f});
  b.add_aimed("pouch_r", spine1, {5.0f, -3.0f, 42.5f}, kX, kZ, {5.0f, -3.0f, 42.5f});
  const int spine2 = b.add("spine2", spine1, {0.3f, 0.0f, 47.0f}, {0.3f, 0.0f, 52.0f}, kX);
  const int spine3 = b.add("spine3", spine2, {0.3f, 0.0f, 52.0f}, {0.6f, 0.0f, 59.5f}, kX);
  const int pack = b.add_aimed("backpack", spine3, {-6.6f, 0.0f, 51.0f}, kX, kZ, {-6.6f, 0.0f, 51.0f});
  const int antenna = b.add("antenna", pack, {-7.2f, -3.2f, 56.5f}, {-7.2f, -3.2f, 66.0f}, kX);
  b.add("antenna_tip", antenna, {-7.2f, -3.2f, 66.0f}, {-7.2f, -3.2f, 67.0f}, kX);
  const int neck = b.add("neck", spine3, {0.6f, 0.0f, 59.5f}, {0.9f, 0.0f, 63.5f}, kX);
  const int head = b.add("head", neck, {0.9f, 0.0f, 63.5f}, {0.9f, 0.0f, 71.0f}, kX);
  b.add("jaw", head, {1.8f, 0.0f, 64.8f}, {4.2f, 0.0f, 62.4f}, kZ);
  b.add_aimed("eye_l", head, {3.7f, 1.35f, 67.0f}, kX, kZ, {4.2f, 1.35f, 67.0f});
  b.add_aimed("eye_r", head, {3.7f, -1.35f, 67.0f}, kX, kZ, {4.2f, -1.35f, 67.0f});
  b.add_aimed("helmet", head, {0.6f, 0.0f, 69.5f}, kX, kZ, {0.6f, 0.0f, 72.0f});
  add_arm(b, spine3, "_l", 1.0f);
  const int hand_r = add_arm(b, spine3, "_r", -1.0f);
  // The rifle is held in the right fist, barrel forward; its parts are joints of their own so that
  // clips (and users) can move the magazine or put a muzzle flash at "rifle_muzzle".
  const Vec3 grip(1.2f, -10.9f, 32.0f);
  const int rifle = b.add_aimed("rifle", hand_r, grip, kX, kZ, grip + Vec3(20.0f, 0.0f, 0.0f));
  b.add_aimed("rifle_stock", rifle, grip + Vec3(-3.5f, 0.0f, 0.6f), -kX, kZ, grip + Vec3(-11.0f, 0.0f, 0.2f));
  b.add_aimed("rifle_mag", rifle, grip + Vec3(3.6f, 0.0f, -0.6f), -kZ, kX, grip + Vec3(4.2f, 0.0f, -4.5f));
  b.add_aimed("rifle_sight", rifle, grip + Vec3(2.0f, 0.0f, 2.6f), kX, kZ, grip + Vec3(4.0f, 0.0f, 2.6f));
  b.add_aimed("rifle_muzzle", rifle, grip + Vec3(21.5f, 0.0f, 1.0f), kX, kZ, grip + Vec3(22.5f, 0.0f, 1.0f));
  return b.take();
}

}  // namespace guff::sample::detail
