// The soldier's animation clips. Each clip is a function of time that poses the skeleton by
// rotating joints about MODEL axes as they are in the bind pose (X forward, Y left, Z up), which
// keeps the tables readable ("thigh pitch about Y"), plus a few translations (root motion, pelvis)
// and an aim constraint for the hand that holds the rifle. The result is baked per frame into an
// md5anim the way id's exporter does it: baseframe = frame 0, only moving components flagged.
//
// Sign conventions used below (right-hand rule): a positive rotation about +Y pitches a joint's
// +Z towards +X, so a hanging limb swings BACK and an upright torso leans FORWARD; a positive
// rotation about +Z (yaw) turns +X towards +Y (to the character's left); a positive rotation about
// +X rolls +Y towards +Z.

#include "fp_strict.h"  // first: see there

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <utility>

#include "soldier_internal.h"

namespace guff::sample::detail {
namespace {

const Vec3 kX(1.0f, 0.0f, 0.0f);
const Vec3 kY(0.0f, 1.0f, 0.0f);
const Vec3 kZ(0.0f, 0.0f, 1.0f);
constexpr int kFrameRate = 24;
constexpr double kTwoPi = 6.283185307179586;

float fsin(double x) { return static_cast<float>(det_sin(x)); }
float fcos(double x) { return static_cast<float>(det_cos(x)); }

// 0 outside [a, b], a smooth hump (sin^2) peaking at 1 in the middle.
float hump(float t, float a, float b) {
  if (t <= a || t >= b) return 0.0f;
  const float s = fsin(3.141592653589793 * static_cast<double>((t - a) / (b - a)));
  return s * s;
}

// A recoil kick starting at t0: x/tau * e^(1 - x/tau), peak 1 at t0 + tau, decaying after.
float kick(float t, float t0, float tau) {
  if (t <= t0) return 0.0f;
  const double x = static_cast<double>((t - t0) / tau);
  return static_cast<float>(x * det_exp(1.0 - x));
}

class Pose {
 public:
  explicit Pose(const Rig& rig)
      : rig_(rig),
        delta_(rig.joints.size(), Quat(1.0f, 0.0f, 0.0f, 0.0f)),
        offset_(rig.joints.size(), Vec3(0.0f)),
        aim_(rig.joints.size(), Quat(1.0f, 0.0f, 0.0f, 0.0f)),
        aim_weight_(rig.joints.size(), 0.0f) {}

  int j(std::string_view name) const { return rig_.at(name); }
  const Rig& rig() const { return rig_; }

  // Rotates joint `name` by `degrees` about `axis` (model axes at the bind pose).
  void turn(std::string_view name, const Vec3& axis, float degrees) {
    if (degrees == 0.0f) return;
    const size_t i = static_cast<size_t>(j(name));
    const Vec3 local_axis = rotate(glm::conjugate(rig_.joints[i].bind.rotation), axis);
    delta_[i] = delta_[i] * axis_angle(local_axis, degrees);
  }
  void pitch(std::string_view name, float degrees) { turn(name, kY, degrees); }
  void yaw(std::string_view name, float degrees) { turn(name, kZ, degrees); }
  void roll(std::string_view name, float degrees) { turn(name, kX, degrees); }

  // Moves joint `name` by `offset` given in model axes at the bind pose.
  void move(std::string_view name, const Vec3& offset) {
    const size_t i = static_cast<size_t>(j(name));
    const int p = rig_.joints[i].parent;
    offset_[i] += p < 0 ? offset : rotate(glm::conjugate(rig_.joints[static_cast<size_t>(p)].bind.rotation), offset);
  }

  // Blends the joint's final model-space rotation towards `rotation` * (its bind rotation).
  void aim(std::string_view name, const Quat& rotation, float weight) {
    const size_t i = static_cast<size_t>(j(name));
    aim_[i] = rotation;
    aim_weight_[i] = weight;
  }

  // Parent-relative transforms (what an md5anim frame stores), after the aim constraints.
  std::vector<Transform> locals() const {
    const size_t n = rig_.joints.size();
    std::vector<Transform> local(n), model(n);
    for (size_t i = 0; i < n; ++i) {
      const RigJoint& rj = rig_.joints[i];
      local[i].translation = rj.local.translation + offset_[i];
      local[i].rotation = glm::normalize(rj.local.rotation * delta_[i]);
      const Transform parent = rj.parent < 0 ? Transform{} : model[static_cast<size_t>(rj.parent)];
      model[i] = compose(parent, local[i]);
      if (aim_weight_[i] > 0.0f) {
        const Quat target = glm::normalize(aim_[i] * rj.bind.rotation);
        const Quat blended = nlerp(model[i].rotation, target, aim_weight_[i]);
        local[i].rotation = glm::normalize(glm::conjugate(parent.rotation) * blended);
        model[i] = compose(parent, local[i]);
      }
    }
    return local;
  }

 private:
  const Rig& rig_;
  std::vector<Quat> delta_;
  std::vector<Vec3> offset_;
  std::vector<Quat> aim_;
  std::vector<float> aim_weight_;
};

// Hand posture shared by every clip: the right fist closed round the rifle, the left hand relaxed.
void hands(Pose& p) {
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    for (int s = 1; s <= 3; ++s) {
      const std::string n = std::string(f) + std::to_string(s);
      p.roll(n + "_r", 55.0f);
      p.roll(n + "_l", -15.0f);
    }
  }
  for (int s = 1; s <= 3; ++s) {
    p.roll("thumb" + std::to_string(s) + "_r", 25.0f);
    p.roll("thumb" + std::to_string(s) + "_l", -8.0f);
  }
  p.pitch("forearm_l", -8.0f);
  p.pitch("forearm_r", -12.0f);
}

// Bends both legs so that the thighs lean forward and the shins back by `degrees` from vertical
// while the feet stay flat, and lowers the pelvis by exactly the height the legs lose (thigh and
// shin together are ~33 units), so the feet stay on the floor.
void crouch(Pose& p, float degrees) {
  for (const char* s : {"_l", "_r"}) {
    p.pitch(std::string("thigh") + s, -degrees);
    p.pitch(std::string("shin") + s, 2.0f * degrees);
    p.pitch(std::string("foot") + s, -degrees);
  }
  p.move("pelvis", Vec3(0.0f, 0.0f, -33.0f * (1.0f - fcos(static_cast<double>(radians(degrees))))));
}

// Piecewise curve through (time, value) keys, eased (smoothstep) between keys, held after the last.
float keyed(float t, std::initializer_list<std::pair<float, float>> keys) {
  const std::pair<float, float>* prev = keys.begin();
  if (t <= prev->first) return prev->second;
  for (const auto* k = keys.begin() + 1; k != keys.end(); prev = k, ++k)
    if (t < k->first) return glm::mix(prev->second, k->second, smoothstep(prev->first, k->first, t));
  return prev->second;
}

// The rifle held up: `a` in [0, 1] blends it in, `muzzle_down` tilts the aim (degrees, + = down).
void shoulder_rifle(Pose& p, float a, float muzzle_down) {
  p.pitch("upperarm_r", -58.0f * a);
  p.roll("upperarm_r", -18.0f * a);
  p.pitch("forearm_r", -72.0f * a);
  // The left hand goes under the handguard and closes round it.
  p.pitch("upperarm_l", -48.0f * a);
  p.roll("upperarm_l", -26.0f * a);
  p.pitch("forearm_l", -50.0f * a);
  p.yaw("forearm_l", -20.0f * a);
  for (const char* f : {"index", "middle", "ring", "pinky"})
    for (int s = 1; s <= 3; ++s) p.roll(std::string(f) + std::to_string(s) + "_l", -35.0f * a);
  p.aim("hand_r", axis_angle(kY, muzzle_down), a);
  p.pitch("spine1", 3.0f * a);
  p.yaw("spine2", -6.0f * a);
  p.pitch("head", 6.0f * a);
  p.yaw("head", 4.0f * a);
  crouch(p, 10.0f * a);
}

void idle(Pose& p, float /*t*/, float phase) {
  const double w = kTwoPi * static_cast<double>(phase);
  const float breath = fsin(w);
  p.pitch("spine2", -0.8f * breath);
  p.pitch("spine3", -1.2f * breath);
  p.roll("clavicle_l", 1.5f * breath);
  p.roll("clavicle_r", -1.5f * breath);
  p.yaw("head", 3.0f * fsin(w + 1.0));
  p.pitch("head", 1.5f * fsin(2.0 * w));
  p.pitch("upperarm_l", 1.5f * fsin(w + 0.5));
  p.pitch("upperarm_r", 1.0f * fsin(w + 0.5));
}

// One gait cycle: phase 0 = legs passing (left leg in mid-swing), sin > 0 = left leg forward.
struct Gait {
  float thigh, knee_stance, knee_swing, bob, bob_base, pelvis_yaw, spine_yaw, arm, elbow, lean;
};

// Vertical distance from hip to ankle for a thigh pitched `thigh` degrees and a knee bent `knee`
// degrees (both about Y, measured from the bind pose's nearly vertical leg).
float leg_reach(const Pose& p, float thigh, float knee) {
  const Rig& rig = p.rig();
  const Vec3 hip = rig.joints[static_cast<size_t>(rig.at("thigh_l"))].bind.translation;
  const Vec3 knee_pos = rig.joints[static_cast<size_t>(rig.at("shin_l"))].bind.translation;
  const Vec3 ankle = rig.joints[static_cast<size_t>(rig.at("foot_l"))].bind.translation;
  const float upper = glm::length(knee_pos - hip), lower = glm::length(ankle - knee_pos);
  return upper * fcos(static_cast<double>(radians(thigh))) + lower * fcos(static_cast<double>(radians(thigh + knee)));
}

void gait(Pose& p, float phase, const Gait& g) {
  const double w = kTwoPi * static_cast<double>(phase);
  const float s = fsin(w), c = fcos(w);
  const float lift_l = std::max(0.0f, c), lift_r = std::max(0.0f, -c);
  const float thigh_l = -g.thigh * s - g.lean * 0.5f, thigh_r = g.thigh * s - g.lean * 0.5f;
  const float knee_l = g.knee_stance + g.knee_swing * lift_l * lift_l;
  const float knee_r = g.knee_stance + g.knee_swing * lift_r * lift_r;
  p.pitch("thigh_l", thigh_l);
  p.pitch("thigh_r", thigh_r);
  p.pitch("shin_l", knee_l);
  p.pitch("shin_r", knee_r);
  p.pitch("foot_l", -0.95f * (thigh_l + knee_l));
  p.pitch("foot_r", -0.95f * (thigh_r + knee_r));
  p.pitch("toe_l", -8.0f * lift_r * std::max(0.0f, s));
  p.pitch("toe_r", -8.0f * lift_l * std::max(0.0f, -s));
  // The pelvis rides on the longer (stance) leg: its height follows the legs' vertical reach, so
  // it dips at mid-stride twice per cycle; `bob` adds a lift while the legs pass (the run's flight).
  const float reach = std::max(leg_reach(p, thigh_l, knee_l), leg_reach(p, thigh_r, knee_r));
  const float lift = g.bob * 0.5f * (1.0f + fcos(2.0 * w));
  p.move("pelvis", Vec3(0.0f, 0.0f, reach - leg_reach(p, 0.0f, 0.0f) + g.bob_base + lift));
  p.yaw("pelvis", -g.pelvis_yaw * s);
  p.roll("pelvis", 2.0f * c);
  p.pitch("spine1", g.lean);
  p.yaw("spine1", g.spine_yaw * s);
  p.yaw("spine2", g.spine_yaw * s);
  p.yaw("spine3", g.spine_yaw * s);
  p.pitch("head", -0.8f * g.lean);
  p.yaw("head", -0.3f * g.pelvis_yaw * s);
  // Arms counter-swing; the right one carries the rifle and swings less.
  p.pitch("upperarm_l", g.arm * s);
  p.pitch("forearm_l", -g.elbow - 8.0f * std::max(0.0f, -s));
  p.pitch("upperarm_r", -0.35f * g.arm * s - 0.4f * g.elbow);
  p.pitch("forearm_r", -1.2f * g.elbow);
}

void walk(Pose& p, float t, float phase) {
  p.move("origin", Vec3(60.0f * t, 0.0f, 0.0f));
  gait(p, phase, Gait{22.0f, 8.0f, 38.0f, 0.0f, 0.0f, 5.0f, 2.0f, 14.0f, 12.0f, 2.0f});
  p.aim("hand_r", axis_angle(kY, 10.0f), 0.5f);
}

void run(Pose& p, float t, float phase) {
  p.move("origin", Vec3(180.0f * t, 0.0f, 0.0f));
  gait(p, phase, Gait{36.0f, 14.0f, 80.0f, 1.5f, 0.0f, 8.0f, 3.0f, 26.0f, 68.0f, 12.0f});
  p.aim("hand_r", axis_angle(kY, 15.0f), 0.6f);
}

void attack(Pose& p, float t, float /*phase*/) {
  const float a = smoothstep(0.0f, 0.35f, t) * (1.0f - smoothstep(1.2f, 1.5f, t));
  float r = 0.0f;
  for (const float shot : {0.5f, 0.75f, 1.0f}) r += kick(t, shot, 0.04f);
  shoulder_rifle(p, a, -7.0f * r);
  p.pitch("spine3", -3.0f * r);
  p.pitch("upperarm_r", 5.0f * r);
  p.pitch("head", -2.0f * r);
  // The rifle itself slides back into the shoulder a little.
  p.move("rifle", Vec3(-0.8f * r, 0.0f, 0.0f));
}

void pain(Pose& p, float t, float /*phase*/) {
  const float e = smoothstep(0.0f, 0.12f, t) * (1.0f - smoothstep(0.15f, 0.58f, t));
  p.pitch("spine1", -6.0f * e);
  p.pitch("spine2", -6.0f * e);
  p.pitch("spine3", -5.0f * e);
  p.yaw("spine2", 6.0f * e);
  p.pitch("head", 10.0f * e);
  p.move("pelvis", Vec3(-1.5f * e, 0.0f, 0.0f));
  crouch(p, 12.0f * e);
  for (const char* s : {"_l", "_r"}) {
    const float sign = s[1] == 'l' ? 1.0f : -1.0f;
    p.pitch(std::string("upperarm") + s, 10.0f * e);
    p.roll(std::string("upperarm") + s, sign * 12.0f * e);
    p.pitch(std::string("forearm") + s, -15.0f * e);
    p.roll(std::string("clavicle") + s, sign * 6.0f * e);
  }
}

// Hit, knees buckle into a squat while leaning back, then the body rolls onto its back with the
// knees up and lies still. The legs are posed by WORLD pitch angles (thigh, shin, foot relative to
// the vertical) chosen so that the feet never go through the floor; the local angles follow.
void death(Pose& p, float t, float /*phase*/) {
  const float thigh = keyed(t, {{0.0f, 0.0f}, {0.3f, -25.0f}, {0.75f, -70.0f}, {0.95f, -88.0f}, {1.1f, -130.0f}});
  const float shin = keyed(t, {{0.0f, 0.0f}, {0.3f, 25.0f}, {0.75f, 70.0f}, {0.95f, 80.0f}, {1.1f, 40.0f}});
  const float lean = keyed(t, {{0.0f, 0.0f}, {0.3f, 0.0f}, {0.75f, -25.0f}, {0.95f, -62.0f}, {1.1f, -74.0f}});
  const float drop = keyed(t, {{0.0f, 0.0f}, {0.3f, -3.2f}, {0.75f, -22.4f}, {0.95f, -29.0f}, {1.1f, -31.0f}});
  const float back = keyed(t, {{0.0f, 0.0f}, {0.3f, 0.5f}, {0.75f, -2.0f}, {0.95f, -6.0f}, {1.1f, -10.0f}});
  const float curl = keyed(t, {{0.0f, 0.0f}, {0.3f, 12.0f}, {0.75f, 5.0f}, {1.1f, -3.0f}});
  const float fall = keyed(t, {{0.3f, 0.0f}, {1.1f, 1.0f}});
  const float bounce = 0.6f * hump(t, 1.1f, 1.35f);
  p.move("pelvis", Vec3(back, 0.0f, drop + bounce));
  p.pitch("pelvis", lean);
  p.roll("pelvis", 6.0f * fall);
  p.pitch("spine1", curl);
  p.pitch("spine2", 0.7f * curl);
  p.pitch("spine3", 0.5f * curl);
  p.pitch("head", keyed(t, {{0.0f, 0.0f}, {0.3f, 15.0f}, {0.75f, 5.0f}, {1.1f, -12.0f}}));
  p.yaw("head", 30.0f * fall);
  for (const char* s : {"_l", "_r"}) {
    const float sign = s[1] == 'l' ? 1.0f : -1.0f;
    p.pitch(std::string("thigh") + s, thigh - lean);
    p.pitch(std::string("shin") + s, shin - thigh);
    p.pitch(std::string("foot") + s, -shin);
    // The knees fall apart a little, unevenly, so the legs do not look like one.
    p.roll(std::string("thigh") + s, sign * (sign > 0.0f ? 10.0f : 5.0f) * fall);
    p.roll(std::string("upperarm") + s, sign * keyed(t, {{0.0f, 0.0f}, {0.3f, 10.0f}, {0.75f, 25.0f}, {1.1f, 55.0f}}));
    p.pitch(std::string("upperarm") + s, keyed(t, {{0.0f, 0.0f}, {0.3f, -10.0f}, {0.75f, -20.0f}, {1.1f, 0.0f}}));
    p.pitch(std::string("forearm") + s, -20.0f * fall);
  }
  // The rifle ends up lying flat beside the body instead of pointing at the sky.
  p.aim("hand_r", axis_angle(kZ, 60.0f), fall);
}

void alert(Pose& p, float t, float /*phase*/) {
  const float a = smoothstep(0.0f, 0.5f, t);
  const float look = hump(t, 0.0f, 0.7f);
  shoulder_rifle(p, 0.85f * a, 20.0f);
  p.yaw("head", 35.0f * look + 8.0f * a);
  p.yaw("neck", 10.0f * look);
  p.yaw("spine2", 8.0f * look);
}

void patrol_turn(Pose& p, float t, float /*phase*/) {
  p.yaw("origin", 90.0f * smoothstep(0.05f, 0.95f, t));
  const float step_l = hump(t, 0.05f, 0.5f), step_r = hump(t, 0.45f, 0.95f);
  p.pitch("thigh_l", -20.0f * step_l);
  p.pitch("shin_l", 35.0f * step_l);
  p.pitch("foot_l", -12.0f * step_l);
  p.pitch("thigh_r", -20.0f * step_r);
  p.pitch("shin_r", 35.0f * step_r);
  p.pitch("foot_r", -12.0f * step_r);
  p.yaw("head", 20.0f * hump(t, 0.0f, 0.7f));
}

struct ClipDef {
  const char* name;
  int frames;
  bool cycles;
  void (*pose)(Pose&, float t, float phase);
};

constexpr std::array<ClipDef, 8> kClips = {{
    {"idle", 49, true, idle},                 // 2 s breathing loop
    {"walk", 25, true, walk},                 // 1 s gait cycle, 60 units/s
    {"run", 17, true, run},                   // 0.67 s cycle, 180 units/s
    {"attack", 37, false, attack},            // 1.5 s: raise, three shots, lower
    {"pain", 15, false, pain},                // 0.58 s flinch
    {"death", 37, false, death},              // 1.5 s fall, then lie still
    {"alert", 20, false, alert},              // 0.79 s: look round, rifle to the ready
    {"patrol_turn", 25, false, patrol_turn},  // 1 s quarter turn to the left
}};

// The id exporter's threshold: a component is animated if it moves more than this from frame 0.
constexpr float kAnimatedEpsilon = 1e-5f;

md5::AnimFile bake(const Rig& rig, const md5::MeshFile& mesh, const ClipDef& def) {
  const size_t n = rig.joints.size();
  const int frames = def.frames;
  std::vector<std::vector<std::array<float, 6>>> values(static_cast<size_t>(frames),
                                                        std::vector<std::array<float, 6>>(n));
  for (int f = 0; f < frames; ++f) {
    const float t = static_cast<float>(f) / static_cast<float>(kFrameRate);
    // Looping clips evaluate their last frame at phase 0, so it equals frame 0 exactly; only the
    // root translation (a function of t) keeps advancing.
    const int loop_len = frames - 1;
    const float phase = def.cycles ? static_cast<float>(f % loop_len) / static_cast<float>(loop_len)
                                   : static_cast<float>(f) / static_cast<float>(loop_len);
    Pose pose(rig);
    hands(pose);
    def.pose(pose, t, phase);
    const std::vector<Transform> local = pose.locals();
    for (size_t i = 0; i < n; ++i) {
      const Vec3 q = md5_from_quat(local[i].rotation);
      values[static_cast<size_t>(f)][i] = {
          local[i].translation.x, local[i].translation.y, local[i].translation.z, q.x, q.y, q.z};
    }
  }

  md5::AnimFile anim;
  anim.commandline = std::string("guff sample soldier clip ") + def.name;
  anim.frame_rate = kFrameRate;
  anim.num_frames = frames;
  int components = 0;
  for (size_t i = 0; i < n; ++i) {
    md5::AnimJoint aj;
    aj.name = rig.joints[i].name;
    aj.parent = rig.joints[i].parent;
    for (int c = 0; c < 6; ++c) {
      for (int f = 1; f < frames; ++f) {
        if (std::fabs(values[static_cast<size_t>(f)][i][static_cast<size_t>(c)] -
                      values[0][i][static_cast<size_t>(c)]) > kAnimatedEpsilon) {
          aj.flags |= 1 << c;
          break;
        }
      }
    }
    aj.start = aj.flags != 0 ? components : 0;
    components += std::popcount(static_cast<unsigned>(aj.flags));
    anim.hierarchy.push_back(std::move(aj));
    const auto& v0 = values[0][i];
    anim.baseframe.push_back(md5::BaseJoint{Vec3(v0[0], v0[1], v0[2]), Vec3(v0[3], v0[4], v0[5])});
  }
  anim.num_animated_components = components;
  anim.components.reserve(static_cast<size_t>(frames * components));
  for (int f = 0; f < frames; ++f)
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 6; ++c)
        if ((anim.hierarchy[i].flags >> c) & 1)
          anim.components.push_back(values[static_cast<size_t>(f)][i][static_cast<size_t>(c)]);

  std::vector<Transform> model;
  for (int f = 0; f < frames; ++f) {
    frame_model_space(anim, f, model);
    anim.bounds.push_back(skinned_bounds(mesh, model));
  }
  return anim;
}

}  // namespace

void frame_model_space(const md5::AnimFile& anim, int f, std::vector<Transform>& out) {
  const size_t n = anim.hierarchy.size();
  out.resize(n);
  const float* values = anim.frame(f);
  for (size_t i = 0; i < n; ++i) {
    const md5::AnimJoint& aj = anim.hierarchy[i];
    float c[6] = {anim.baseframe[i].position.x,    anim.baseframe[i].position.y,    anim.baseframe[i].position.z,
                  anim.baseframe[i].orientation.x, anim.baseframe[i].orientation.y, anim.baseframe[i].orientation.z};
    int k = aj.start;
    for (int b = 0; b < 6; ++b)
      if ((aj.flags >> b) & 1) c[b] = values[k++];
    const Transform local{Vec3(c[0], c[1], c[2]), quat_from_md5(Vec3(c[3], c[4], c[5]))};
    out[i] = aj.parent < 0 ? local : compose(out[static_cast<size_t>(aj.parent)], local);
  }
}

Aabb skinned_bounds(const md5::MeshFile& mesh, const std::vector<Transform>& model) {
  Aabb box;
  for (const md5::MeshPart& part : mesh.meshes) {
    for (const md5::MeshVertex& v : part.vertices) {
      Vec3 p(0.0f);
      for (int k = 0; k < v.weight_count; ++k) {
        const md5::MeshWeight& w = part.weights[static_cast<size_t>(v.weight_start + k)];
        p += w.bias * transform_point(model[static_cast<size_t>(w.joint)], w.position);
      }
      box.add(p);
    }
  }
  return box;
}

std::vector<SampleClip> build_clips(const Rig& rig, const md5::MeshFile& mesh) {
  std::vector<SampleClip> clips;
  for (const ClipDef& def : kClips) clips.push_back(SampleClip{def.name, bake(rig, mesh, def), def.cycles});
  return clips;
}

}  // namespace guff::sample::detail
