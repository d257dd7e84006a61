#include "support/synthetic.h"

#include <cmath>

namespace guff::test {

Quat axis_angle(Vec3 axis, float radians) {
  axis = glm::normalize(axis);
  const float s = std::sin(0.5f * radians);
  return Quat(std::cos(0.5f * radians), axis.x * s, axis.y * s, axis.z * s);
}

md5::MeshFile make_chain_mesh(int joints) {
  md5::MeshFile m;
  m.commandline = "synthetic chain";
  Transform model{};
  for (int j = 0; j < joints; ++j) {
    const Transform local{j == 0 ? Vec3(0.0f) : Vec3(10.0f, 0.0f, 0.0f), axis_angle(Vec3(0, 0, 1), 0.1f * float(j))};
    model = j == 0 ? local : compose(model, local);
    m.joints.push_back({"j" + std::to_string(j), j - 1, model.translation, md5_from_quat(model.rotation)});
  }
  // A box around the chain, in model space; each corner weighted to two joints.
  md5::MeshPart part;
  part.shader = "box";
  const float len = 10.0f * float(joints - 1);
  int k = 0;
  for (int c = 0; c < 8; ++c) {
    const Vec3 p((c & 1) ? len : 0.0f, (c & 2) ? 3.0f : -3.0f, (c & 4) ? 3.0f : -3.0f);
    const int ja = (c & 1) ? joints - 1 : 0;
    const int jb = (c & 1) ? joints - 2 : 1;
    part.vertices.push_back({Vec2(0.1f * float(c), 0.5f), k, 2});
    for (const auto& [j, bias] : {std::pair{ja, 0.75f}, std::pair{jb, 0.25f}}) {
      const Transform joint{m.joints[size_t(j)].position, quat_from_md5(m.joints[size_t(j)].orientation)};
      part.weights.push_back({j, bias, transform_point(inverse(joint), p)});
      ++k;
    }
  }
  // Faces as quads whose corners run clockwise seen from outside (Doom's front face, right-handed
  // Z up), split into two triangles that keep that order.
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& q : quads) {
    part.triangles.push_back({q[0], q[1], q[2]});
    part.triangles.push_back({q[0], q[2], q[3]});
  }
  m.meshes.push_back(std::move(part));
  return m;
}

md5::AnimFile make_chain_anim(int joints, int frames, float root_step) {
  md5::AnimFile a;
  a.commandline = "synthetic chain";
  a.frame_rate = 24;
  a.num_frames = frames;
  a.num_animated_components = 6 * joints;
  for (int j = 0; j < joints; ++j) {
    a.hierarchy.push_back({"j" + std::to_string(j), j - 1, 63, 6 * j});
    const Vec3 t = j == 0 ? Vec3(5.0f, 1.0f, 0.0f) : Vec3(10.0f, 0.0f, 0.0f);
    a.baseframe.push_back({t, md5_from_quat(axis_angle(Vec3(0, 0, 1), 0.1f * float(j)))});
  }
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < joints; ++j) {
      Vec3 t = a.baseframe[size_t(j)].position;
      if (j == 0) t.x += root_step * float(f);
      const Vec3 q = md5_from_quat(axis_angle(Vec3(0, 0, 1), 0.1f * float(j) + 0.3f * float(f)));
      for (float c : {t.x, t.y, t.z, q.x, q.y, q.z}) a.components.push_back(c);
    }
    a.bounds.push_back(Aabb{Vec3(-1.0f + float(f), -4.0f, -4.0f), Vec3(40.0f + float(f), 4.0f, 4.0f)});
  }
  return a;
}

}  // namespace guff::test
