// The soldier's geometry: every body part is a "tube", a sequence of rings swept along a polyline
// (limbs, torso, fingers), a sphere-like profile (head, helmet, eyes) or a box-like one (rifle,
// gear; the cross-section is a superellipse). Rings give natural places for smooth skinning: each
// ring is weighted to the nearby bones with a compact kernel, so vertices near a joint blend two to
// four joints while the middle of a long bone follows one.

#include "fp_strict.h"  // first: see there

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <functional>

#include "soldier_internal.h"

namespace guff::sample::detail {
namespace {

struct Influence {
  int joint = 0;
  float weight = 0.0f;
};
using Influences = std::vector<Influence>;

// Sorts by weight (ties by joint index, so the result does not depend on candidate order), keeps
// the four largest and normalises them to sum 1.
Influences finish(Influences in) {
  std::sort(in.begin(), in.end(), [](const Influence& a, const Influence& b) {
    return a.weight != b.weight ? a.weight > b.weight : a.joint < b.joint;
  });
  if (in.size() > 4) in.resize(4);
  float sum = 0.0f;
  for (const Influence& i : in) sum += i.weight;
  for (Influence& i : in) i.weight /= sum;
  return in;
}

float distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const float len2 = glm::dot(ab, ab);
  const float t = len2 > 0.0f ? std::clamp(glm::dot(p - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
  return glm::length(p - (a + t * ab));
}

// Influences of a point from candidate bones: kernel (1 - (d/r)^2)^2 for d < r, zero beyond; a
// point farther than r from every bone follows the nearest one (the first listed on ties).
Influences bone_influences(const Rig& rig, const std::vector<int>& bones, float radius, const Vec3& p) {
  Influences out;
  int nearest = bones.front();
  float nearest_d = INFINITY;
  for (const int j : bones) {
    const RigJoint& joint = rig.joints[static_cast<size_t>(j)];
    const float d = distance_to_segment(p, joint.bind.translation, joint.tip);
    if (d < nearest_d) {
      nearest_d = d;
      nearest = j;
    }
    if (d < radius) {
      const float u = 1.0f - (d / radius) * (d / radius);
      out.push_back({j, u * u});
    }
  }
  // Drop contributions too small to matter: they would only cost skinning time.
  float best = 0.0f;
  for (const Influence& i : out) best = std::max(best, i.weight);
  std::erase_if(out, [&](const Influence& i) { return i.weight < 0.02f * best; });
  if (out.empty()) out.push_back({nearest, 1.0f});
  return finish(std::move(out));
}

struct Station {
  Vec3 centre;
  float rn;  // radius along the ring frame's n (the hint direction made perpendicular)
  float rb;  // radius along b = t x n
};

struct Tube {
  std::vector<Station> stations;
  int rings_per_span = 2;
  int segments = 12;
  Vec3 hint{1.0f, 0.0f, 0.0f};
  // Cross-section exponent: 1 = ellipse, 0.5 = rounded square, 0.25 = nearly a box.
  float squareness = 1.0f;
  // Distance of the closing pole beyond the first / last ring along the tube (0 = flat cap).
  float cap_start = 0.0f;
  float cap_end = 0.0f;
  std::vector<int> bones;           // candidate joints
  float blend = 2.0f;               // kernel radius
  Vec4 uv{0.0f, 0.0f, 1.0f, 1.0f};  // u0 v0 u1 v1
  // Optional per-vertex adjustment of the ring's influences (e.g. the jaw in the head).
  std::function<Influences(const Vec3& vertex, Influences ring)> adjust;
};

float shaped(double c, float e) {
  // sign(c) * |c|^e for e in {1, 0.5, 0.25}, with sqrt only (deterministic).
  const float a = static_cast<float>(std::fabs(c));
  float m = a;
  if (e <= 0.3f) {
    m = std::sqrt(std::sqrt(a));
  } else if (e <= 0.6f) {
    m = std::sqrt(a);
  }
  return c < 0.0 ? -m : m;
}

class SectionBuilder {
 public:
  SectionBuilder(const Rig& rig, std::string name) : rig_(rig) {
    part_.name = name;
    part_.shader = "models/guff/soldier/" + name;
    inverse_bind_.reserve(rig.joints.size());
    for (const RigJoint& j : rig.joints) inverse_bind_.push_back(inverse(j.bind));
  }

  int vertex(const Vec3& p, Vec2 uv, const Influences& influences) {
    md5::MeshVertex v;
    v.uv = glm::clamp(uv, Vec2(0.0f), Vec2(1.0f));
    v.weight_start = static_cast<int>(part_.weights.size());
    v.weight_count = static_cast<int>(influences.size());
    for (const Influence& i : influences) {
      md5::MeshWeight w;
      w.joint = i.joint;
      w.bias = i.weight;
      // The offset lives in the joint's bind-pose frame: inverse(joint) * p.
      w.position = transform_point(inverse_bind_[static_cast<size_t>(i.joint)], p);
      part_.weights.push_back(w);
    }
    part_.vertices.push_back(v);
    positions_.push_back(p);
    return static_cast<int>(part_.vertices.size()) - 1;
  }

  // Corner order as the md5mesh stores it: clockwise seen from outside.
  void triangle(int a, int b, int c) { part_.triangles.push_back({a, b, c}); }

  void tube(const Tube& t) {
    assert(t.stations.size() >= 2 && !t.bones.empty());
    // Ring centres and radii, linearly interpolated between stations.
    std::vector<Station> rings;
    for (size_t s = 0; s + 1 < t.stations.size(); ++s) {
      const Station& a = t.stations[s];
      const Station& b = t.stations[s + 1];
      for (int r = 0; r < t.rings_per_span; ++r) {
        const float u = static_cast<float>(r) / static_cast<float>(t.rings_per_span);
        rings.push_back({glm::mix(a.centre, b.centre, u), glm::mix(a.rn, b.rn, u), glm::mix(a.rb, b.rb, u)});
      }
    }
    rings.push_back(t.stations.back());
    const int num_rings = static_cast<int>(rings.size());
    const int m = t.segments;

    std::vector<Vec3> tangents(rings.size());
    for (int i = 0; i < num_rings; ++i) {
      const Vec3 a = rings[static_cast<size_t>(std::max(i - 1, 0))].centre;
      const Vec3 b = rings[static_cast<size_t>(std::min(i + 1, num_rings - 1))].centre;
      tangents[static_cast<size_t>(i)] = glm::normalize(b - a);
    }

    // Vertex grid: num_rings x (m + 1); column m repeats column 0 with u = 1 (texture seam).
    std::vector<int> grid;
    grid.reserve(static_cast<size_t>(num_rings * (m + 1)));
    std::vector<Influences> ring_influences;
    for (int i = 0; i < num_rings; ++i) {
      const Station& ring = rings[static_cast<size_t>(i)];
      const Vec3 tan = tangents[static_cast<size_t>(i)];
      Vec3 hint = t.hint;
      if (std::fabs(glm::dot(hint, tan)) > 0.98f) hint = Vec3(hint.z, hint.x, hint.y);
      const Vec3 n = glm::normalize(hint - glm::dot(hint, tan) * tan);
      const Vec3 b = glm::cross(tan, n);
      const Influences base = bone_influences(rig_, t.bones, t.blend, ring.centre);
      ring_influences.push_back(base);
      const float v = glm::mix(t.uv.y, t.uv.w, static_cast<float>(i) / static_cast<float>(num_rings - 1));
      for (int j = 0; j <= m; ++j) {
        const double theta = 6.283185307179586 * static_cast<double>(j % m) / static_cast<double>(m);
        const Vec3 p = ring.centre + ring.rn * shaped(det_cos(theta), t.squareness) * n +
                       ring.rb * shaped(det_sin(theta), t.squareness) * b;
        const float u = glm::mix(t.uv.x, t.uv.z, static_cast<float>(j) / static_cast<float>(m));
        grid.push_back(vertex(p, {u, v}, t.adjust ? t.adjust(p, base) : base));
      }
    }
    const auto at = [&](int i, int j) { return grid[static_cast<size_t>(i * (m + 1) + j)]; };

    // With (n, b, t) right-handed, going round (j+1) then along (i+1) turns outward; Doom wants the
    // inward order, so each quad is written (a, c, b), (b, c, d).
    for (int i = 0; i + 1 < num_rings; ++i) {
      for (int j = 0; j < m; ++j) {
        const int a = at(i, j), b = at(i, j + 1), c = at(i + 1, j), d = at(i + 1, j + 1);
        triangle(a, c, b);
        triangle(b, c, d);
      }
    }
    const float u_mid = 0.5f * (t.uv.x + t.uv.z);
    const Vec3 start_pole = rings.front().centre - t.cap_start * tangents.front();
    const int ps = vertex(start_pole, {u_mid, t.uv.y},
                          t.adjust ? t.adjust(start_pole, ring_influences.front()) : ring_influences.front());
    for (int j = 0; j < m; ++j) triangle(ps, at(0, j), at(0, j + 1));
    const Vec3 end_pole = rings.back().centre + t.cap_end * tangents.back();
    const int pe = vertex(end_pole, {u_mid, t.uv.w},
                          t.adjust ? t.adjust(end_pole, ring_influences.back()) : ring_influences.back());
    for (int j = 0; j < m; ++j) triangle(at(num_rings - 1, j), pe, at(num_rings - 1, j + 1));
  }

  // An ellipsoid as a tube along `axis` from pole to pole (rings at equal polar angles).
  void ellipsoid(Tube t, const Vec3& centre, const Vec3& axis, float r_axis, float rn, float rb, int rings) {
    t.stations.clear();
    for (int i = 1; i < rings; ++i) {
      const double phi = 3.141592653589793 * static_cast<double>(i) / static_cast<double>(rings);
      const float c = static_cast<float>(det_cos(phi));
      const float s = static_cast<float>(det_sin(phi));
      t.stations.push_back({centre - c * r_axis * axis, s * rn, s * rb});
    }
    t.rings_per_span = 1;
    const float first = static_cast<float>(det_cos(3.141592653589793 / static_cast<double>(rings)));
    t.cap_start = r_axis * (1.0f - first);
    t.cap_end = t.cap_start;
    tube(t);
  }

  md5::MeshPart take_part() { return std::move(part_); }
  std::vector<Vec3> take_positions() { return std::move(positions_); }

 private:
  const Rig& rig_;
  md5::MeshPart part_;
  std::vector<Vec3> positions_;
  std::vector<Transform> inverse_bind_;
};

// UV atlas cell (col, row) of a 4 x 4 grid, slightly inset so neighbouring parts do not bleed.
Vec4 cell(int col, int row) {
  const float s = 0.25f, c = static_cast<float>(col), r = static_cast<float>(row);
  return Vec4(c * s + 0.005f, r * s + 0.005f, (c + 1.0f) * s - 0.005f, (r + 1.0f) * s - 0.005f);
}

Vec3 side(Vec3 v, float s) { return Vec3(v.x, s * v.y, v.z); }

const Vec3 kX(1.0f, 0.0f, 0.0f);
const Vec3 kY(0.0f, 1.0f, 0.0f);
const Vec3 kZ(0.0f, 0.0f, 1.0f);

void build_body(SectionBuilder& sb, const Rig& rig) {
  const auto J = [&](std::string_view n) { return rig.at(n); };
  const auto P = [&](std::string_view n) { return rig.joints[static_cast<size_t>(J(n))].bind.translation; };

  // Torso, crotch to shoulders. rn = half depth (X), rb = half width (Y).
  Tube torso;
  torso.stations = {
      {{0.0f, 0.0f, 30.5f}, 3.2f, 5.0f}, {{0.0f, 0.0f, 33.0f}, 4.6f, 7.0f}, {{0.0f, 0.0f, 37.0f}, 4.9f, 7.3f},
      {{0.2f, 0.0f, 41.0f}, 4.5f, 6.4f}, {{0.3f, 0.0f, 45.0f}, 4.8f, 6.7f}, {{0.3f, 0.0f, 49.0f}, 5.4f, 7.4f},
      {{0.3f, 0.0f, 53.0f}, 5.7f, 7.9f}, {{0.4f, 0.0f, 56.5f}, 5.2f, 7.6f}, {{0.5f, 0.0f, 58.8f}, 3.6f, 5.2f},
  };
  torso.rings_per_span = 2;
  torso.segments = 24;
  torso.hint = kX;
  torso.cap_start = 0.6f;
  torso.cap_end = 0.8f;
  torso.bones = {J("pelvis"), J("spine1"), J("spine2"), J("spine3"), J("neck")};
  torso.blend = 3.0f;
  torso.uv = Vec4(0.0f, 0.0f, 0.5f, 0.5f);
  sb.tube(torso);

  Tube neck;
  neck.stations = {{{0.5f, 0.0f, 57.5f}, 2.4f, 2.4f},
                   {{0.7f, 0.0f, 61.0f}, 2.2f, 2.2f},
                   {{0.9f, 0.0f, 64.5f}, 2.1f, 2.1f}};
  neck.rings_per_span = 3;
  neck.segments = 16;
  neck.hint = kX;
  neck.bones = {J("spine3"), J("neck"), J("head")};
  neck.blend = 2.0f;
  neck.uv = cell(2, 0);
  sb.tube(neck);

  for (const float s : {1.0f, -1.0f}) {
    const std::string sfx = s > 0.0f ? "_l" : "_r";
    const Vec3 hip = P("thigh" + sfx), knee = P("shin" + sfx), ankle = P("foot" + sfx);
    Tube leg;
    leg.stations = {
        {hip + Vec3(0.0f, 0.0f, 1.5f), 4.3f, 4.3f}, {glm::mix(hip, knee, 0.45f), 3.6f, 3.5f},     {knee, 2.7f, 2.6f},
        {glm::mix(knee, ankle, 0.35f), 2.8f, 2.6f}, {ankle + Vec3(0.0f, 0.0f, 0.5f), 1.8f, 1.8f},
    };
    leg.rings_per_span = 4;
    leg.segments = 18;
    leg.hint = kX;
    leg.bones = {J("pelvis"), J("thigh" + sfx), J("shin" + sfx), J("foot" + sfx)};
    leg.blend = 3.0f;
    leg.uv = s > 0.0f ? cell(2, 1) : cell(3, 1);
    sb.tube(leg);

    // Boot, heel to toe along X; n = up so rn is the half height, rb the half width.
    const float y = s * 4.5f;
    Tube boot;
    boot.stations = {
        {{-3.0f, y, 2.4f}, 2.4f, 1.9f},
        {{0.0f, y, 2.6f}, 2.5f, 2.0f},
        {{4.6f, y, 1.8f}, 1.7f, 2.0f},
        {{8.4f, y, 1.5f}, 1.4f, 1.7f},
    };
    boot.rings_per_span = 3;
    boot.segments = 16;
    boot.hint = kZ;
    boot.squareness = 0.5f;
    boot.cap_start = 0.3f;
    boot.cap_end = 0.5f;
    boot.bones = {J("foot" + sfx), J("toe" + sfx)};
    boot.blend = 1.5f;
    boot.uv = s > 0.0f ? cell(0, 2) : cell(1, 2);
    sb.tube(boot);

    const Vec3 shoulder = P("upperarm" + sfx), elbow = P("forearm" + sfx), wrist = P("hand" + sfx);
    Tube arm;
    arm.stations = {
        {shoulder + side({0.0f, -1.2f, 0.4f}, s), 2.4f, 2.4f},
        {shoulder, 2.4f, 2.3f},
        {glm::mix(shoulder, elbow, 0.5f), 2.1f, 2.0f},
        {elbow, 1.8f, 1.75f},
        {glm::mix(elbow, wrist, 0.3f), 1.9f, 1.8f},
        {wrist, 1.35f, 1.1f},
    };
    arm.rings_per_span = 3;
    arm.segments = 16;
    arm.hint = kX;
    arm.cap_end = 0.3f;
    arm.bones = {J("clavicle" + sfx), J("upperarm" + sfx),      J("upperarm_twist" + sfx),
                 J("forearm" + sfx),  J("forearm_twist" + sfx), J("hand" + sfx)};
    arm.blend = 3.0f;
    arm.uv = s > 0.0f ? cell(2, 2) : cell(3, 2);
    sb.tube(arm);

    // Palm: a flat rounded box from the wrist to the knuckles (width along X).
    Tube palm;
    const Vec3 knuckles(0.5f, s * 10.85f, 31.3f);
    palm.stations = {{wrist + Vec3(-0.3f, 0.0f, 0.3f), 1.5f, 0.8f},
                     {glm::mix(wrist, knuckles, 0.5f) + Vec3(-0.2f, 0.0f, 0.0f), 2.1f, 0.85f},
                     {knuckles, 2.0f, 0.7f}};
    palm.rings_per_span = 3;
    palm.segments = 16;
    palm.hint = kX;
    palm.squareness = 0.5f;
    palm.cap_start = 0.3f;
    palm.cap_end = 0.2f;
    palm.bones = {J("hand" + sfx),  J("index1" + sfx), J("middle1" + sfx),
                  J("ring1" + sfx), J("pinky1" + sfx), J("forearm_twist" + sfx)};
    palm.blend = 1.5f;
    palm.uv = cell(0, 3);
    sb.tube(palm);

    for (const char* f : {"thumb", "index", "middle", "ring", "pinky"}) {
      const std::string base = std::string(f);
      const int j1 = J(base + "1" + sfx), j2 = J(base + "2" + sfx), j3 = J(base + "3" + sfx);
      const float r = base == "thumb" ? 0.5f : base == "pinky" ? 0.36f : 0.42f;
      Tube finger;
      finger.stations = {{P(base + "1" + sfx), r, r},
                         {P(base + "2" + sfx), 0.95f * r, 0.95f * r},
                         {P(base + "3" + sfx), 0.9f * r, 0.9f * r},
                         {rig.joints[static_cast<size_t>(j3)].tip, 0.75f * r, 0.75f * r}};
      finger.rings_per_span = 3;
      finger.segments = 6;
      finger.hint = base == "thumb" ? kZ : kX;
      finger.cap_end = 0.35f * r;
      finger.bones = {j1, j2, j3, J("hand" + sfx)};
      finger.blend = 0.6f;
      finger.uv = cell(1, 3);
      sb.tube(finger);
    }
  }
}

void build_head(SectionBuilder& sb, const Rig& rig) {
  const int neck = rig.at("neck"), head = rig.at("head"), jaw = rig.at("jaw");
  const Vec3 centre(1.4f, 0.0f, 66.8f);
  Tube skull;
  skull.segments = 24;
  skull.hint = kX;
  skull.bones = {head, neck};
  skull.blend = 2.5f;
  skull.uv = Vec4(0.0f, 0.0f, 1.0f, 0.75f);
  // The lower front of the head follows the jaw, fading in below the mouth line.
  skull.adjust = [jaw, centre](const Vec3& p, Influences ring) {
    const float w = smoothstep(65.8f, 64.4f, p.z) * smoothstep(centre.x + 0.5f, centre.x + 2.5f, p.x);
    if (w <= 0.0f) return ring;
    for (Influence& i : ring) i.weight *= 1.0f - w;
    std::erase_if(ring, [](const Influence& i) { return i.weight <= 0.0f; });
    ring.push_back({jaw, w});
    return finish(std::move(ring));
  };
  sb.ellipsoid(skull, centre, kZ, 4.6f, 4.0f, 3.5f, 16);

  for (const char* e : {"eye_l", "eye_r"}) {
    const int j = rig.at(e);
    Tube eye;
    eye.segments = 8;
    eye.hint = kY;
    eye.bones = {j};
    eye.uv = Vec4(0.0f, 0.8f, 0.2f, 1.0f);
    sb.ellipsoid(eye, rig.joints[static_cast<size_t>(j)].bind.translation, kX, 0.5f, 0.5f, 0.5f, 6);
  }
}

void build_helmet(SectionBuilder& sb, const Rig& rig) {
  Tube helmet;
  // Brim, then a dome closing at the top (z = 72).
  const float cz = 67.8f, rz = 4.2f;
  helmet.stations = {{{1.0f, 0.0f, 66.3f}, 5.6f, 5.0f}, {{1.0f, 0.0f, 66.9f}, 5.7f, 5.1f}};
  for (int i = 1; i < 8; ++i) {
    const double phi = 0.5 * 3.141592653589793 * static_cast<double>(i) / 8.0;
    const float c = static_cast<float>(det_cos(phi));
    const float s = static_cast<float>(det_sin(phi));
    helmet.stations.push_back({{1.0f - 0.3f * s, 0.0f, cz + s * rz}, c * 5.0f + 0.001f, c * 4.5f + 0.001f});
  }
  helmet.rings_per_span = 1;
  helmet.segments = 28;
  helmet.hint = kX;
  helmet.cap_start = 0.0f;
  helmet.cap_end = rz - helmet.stations.back().centre.z + cz;
  helmet.bones = {rig.at("helmet")};
  helmet.uv = Vec4(0.0f, 0.0f, 1.0f, 1.0f);
  sb.tube(helmet);
}

// A box-like tube from a to b with half extents (hn along the hint, hb across).
Tube box(const Vec3& a, const Vec3& b, float hn, float hb, Vec3 hint, int bone, Vec4 uv) {
  Tube t;
  t.stations = {{a, hn, hb}, {glm::mix(a, b, 0.5f), hn, hb}, {b, hn, hb}};
  t.rings_per_span = 1;
  t.segments = 16;
  t.hint = hint;
  t.squareness = 0.25f;
  t.bones = {bone};
  t.uv = uv;
  return t;
}

void build_gear(SectionBuilder& sb, const Rig& rig) {
  const auto J = [&](std::string_view n) { return rig.at(n); };
  const auto P = [&](std::string_view n) { return rig.joints[static_cast<size_t>(J(n))].bind.translation; };
  Tube pack = box({-7.6f, 0.0f, 45.0f}, {-7.6f, 0.0f, 57.0f}, 2.3f, 5.5f, kX, J("backpack"), cell(0, 0));
  pack.stations = {{{-7.6f, 0.0f, 45.0f}, 2.3f, 5.3f},
                   {{-7.8f, 0.0f, 51.0f}, 2.5f, 5.6f},
                   {{-7.6f, 0.0f, 57.0f}, 2.2f, 5.3f}};
  pack.rings_per_span = 2;
  pack.segments = 20;
  sb.tube(pack);

  Tube antenna;
  antenna.stations = {{P("antenna") - Vec3(0.0f, 0.0f, 1.0f), 0.18f, 0.18f},
                      {P("antenna_tip"), 0.12f, 0.12f},
                      {rig.joints[static_cast<size_t>(J("antenna_tip"))].tip, 0.1f, 0.1f}};
  antenna.rings_per_span = 3;
  antenna.segments = 6;
  antenna.hint = kX;
  antenna.cap_end = 0.1f;
  antenna.bones = {J("antenna"), J("antenna_tip")};
  antenna.blend = 3.0f;
  antenna.uv = cell(1, 0);
  sb.tube(antenna);

  for (const char* p : {"pouch_l", "pouch_r"}) {
    const Vec3 c = P(p);
    sb.tube(box(c + Vec3(0.0f, 0.0f, -2.2f), c + Vec3(0.0f, 0.0f, 2.2f), 1.1f, 1.5f, kX, J(p), cell(2, 0)));
  }
  {
    const Vec3 c = P("canteen");
    Tube canteen =
        box(c + Vec3(0.0f, 0.0f, -2.5f), c + Vec3(0.0f, 0.0f, 2.5f), 1.5f, 1.5f, kX, J("canteen"), cell(3, 0));
    canteen.squareness = 1.0f;
    canteen.cap_end = 0.4f;
    sb.tube(canteen);
  }
  {
    const RigJoint& h = rig.joints[static_cast<size_t>(J("holster"))];
    sb.tube(box(h.bind.translation, h.tip, 1.6f, 0.9f, kX, J("holster"), cell(0, 1)));
  }
  for (const float s : {1.0f, -1.0f}) {
    const std::string sfx = s > 0.0f ? "_l" : "_r";
    const Vec3 k = P("knee_pad" + sfx);
    sb.tube(
        box(k + Vec3(0.0f, 0.0f, -2.4f), k + Vec3(0.0f, 0.0f, 2.4f), 0.6f, 2.0f, kX, J("knee_pad" + sfx), cell(1, 1)));
    Tube pad;
    pad.segments = 12;
    pad.hint = kX;
    pad.bones = {J("shoulder_pad" + sfx)};
    pad.uv = cell(2, 1);
    sb.ellipsoid(pad, P("shoulder_pad" + sfx), kZ, 1.2f, 2.9f, 2.6f, 6);
  }
}

void build_rifle(SectionBuilder& sb, const Rig& rig) {
  const auto J = [&](std::string_view n) { return rig.at(n); };
  const Vec3 g = rig.joints[static_cast<size_t>(J("rifle"))].bind.translation;
  const int rifle = J("rifle");
  // Receiver, handguard, barrel and muzzle along +X; stock behind; magazine and grip below.
  sb.tube(box(g + Vec3(-3.0f, 0.0f, 0.8f), g + Vec3(8.5f, 0.0f, 0.8f), 0.75f, 1.1f, kY, rifle, cell(0, 0)));
  sb.tube(box(g + Vec3(8.5f, 0.0f, 0.7f), g + Vec3(15.0f, 0.0f, 0.7f), 0.8f, 0.9f, kY, rifle, cell(1, 0)));
  Tube barrel;
  barrel.stations = {{g + Vec3(15.0f, 0.0f, 1.0f), 0.35f, 0.35f}, {g + Vec3(21.5f, 0.0f, 1.0f), 0.35f, 0.35f}};
  barrel.rings_per_span = 3;
  barrel.segments = 8;
  barrel.hint = kZ;
  barrel.bones = {rifle};
  barrel.uv = cell(2, 0);
  sb.tube(barrel);
  Tube muzzle = barrel;
  muzzle.stations = {{g + Vec3(21.5f, 0.0f, 1.0f), 0.5f, 0.5f}, {g + Vec3(23.0f, 0.0f, 1.0f), 0.45f, 0.45f}};
  muzzle.rings_per_span = 1;
  muzzle.bones = {J("rifle_muzzle")};
  sb.tube(muzzle);
  Tube stock =
      box(g + Vec3(-3.0f, 0.0f, 0.6f), g + Vec3(-11.0f, 0.0f, 0.2f), 0.7f, 1.0f, kY, J("rifle_stock"), cell(3, 0));
  stock.stations[2].rb = 1.7f;
  stock.stations[1].rb = 1.35f;
  sb.tube(stock);
  sb.tube(box(g + Vec3(3.8f, 0.0f, -0.2f), g + Vec3(4.5f, 0.0f, -4.6f), 0.9f, 0.55f, kX, J("rifle_mag"), cell(0, 1)));
  sb.tube(box(g + Vec3(-0.2f, 0.0f, 0.1f), g + Vec3(-0.9f, 0.0f, -3.0f), 0.7f, 0.55f, kX, rifle, cell(1, 1)));
  sb.tube(box(g + Vec3(1.0f, 0.0f, 2.2f), g + Vec3(4.0f, 0.0f, 2.2f), 0.3f, 0.4f, kZ, J("rifle_sight"), cell(2, 1)));
}

}  // namespace

BuiltMesh build_mesh(const Rig& rig) {
  BuiltMesh out;
  out.file.commandline = "guff sample soldier (procedural)";
  for (const RigJoint& j : rig.joints) {
    md5::MeshJoint mj;
    mj.name = j.name;
    mj.parent = j.parent;
    mj.position = j.bind.translation;
    mj.orientation = j.stored_orientation;
    out.file.joints.push_back(std::move(mj));
  }
  const std::array<std::pair<const char*, void (*)(SectionBuilder&, const Rig&)>, 5> sections = {{
      {"body", build_body},
      {"head", build_head},
      {"helmet", build_helmet},
      {"gear", build_gear},
      {"rifle", build_rifle},
  }};
  for (const auto& [name, build] : sections) {
    SectionBuilder sb(rig, name);
    build(sb, rig);
    out.file.meshes.push_back(sb.take_part());
    out.positions.push_back(sb.take_positions());
  }
  return out;
}

}  // namespace guff::sample::detail
