// The built-in soldier: shape, skinning, winding, clips, determinism, and files that load back.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "guff/md5/md5.h"
#include "guff/sample/soldier.h"
#include "support/test_support.h"

namespace guff::sample {
namespace {

const SampleCharacter& soldier() {
  static const SampleCharacter s = make_soldier();
  return s;
}

const SampleClip* find_clip(const std::string& name) {
  for (const SampleClip& c : soldier().clips)
    if (c.name == name) return &c;
  return nullptr;
}

// Doom's skinning formula at the given model-space joints.
Vec3 skin(const md5::MeshPart& part, const md5::MeshVertex& v, const std::vector<Transform>& model) {
  Vec3 p(0.0f);
  for (int k = 0; k < v.weight_count; ++k) {
    const md5::MeshWeight& w = part.weights[static_cast<size_t>(v.weight_start + k)];
    p += w.bias * (model[static_cast<size_t>(w.joint)].translation +
                   rotate(model[static_cast<size_t>(w.joint)].rotation, w.position));
  }
  return p;
}

std::vector<Transform> bind_pose(const md5::MeshFile& mesh) {
  std::vector<Transform> out;
  for (const md5::MeshJoint& j : mesh.joints) out.push_back(Transform{j.position, quat_from_md5(j.orientation)});
  return out;
}

// Model space of frame f, composed from the md5anim's parent-relative values.
std::vector<Transform> frame_pose(const md5::AnimFile& anim, int f) {
  std::vector<Transform> out(anim.hierarchy.size());
  const float* values = anim.frame(f);
  for (size_t i = 0; i < anim.hierarchy.size(); ++i) {
    const md5::AnimJoint& j = anim.hierarchy[i];
    float c[6] = {anim.baseframe[i].position.x,    anim.baseframe[i].position.y,    anim.baseframe[i].position.z,
                  anim.baseframe[i].orientation.x, anim.baseframe[i].orientation.y, anim.baseframe[i].orientation.z};
    int k = j.start;
    for (int b = 0; b < 6; ++b)
      if (j.flags & (1 << b)) c[b] = values[k++];
    const Transform local{Vec3(c[0], c[1], c[2]), quat_from_md5(Vec3(c[3], c[4], c[5]))};
    out[i] = j.parent < 0 ? local : compose(out[static_cast<size_t>(j.parent)], local);
  }
  return out;
}

// All six components (Tx..Qz) of every joint in frame f.
std::vector<float> full_frame(const md5::AnimFile& anim, int f) {
  std::vector<float> out;
  const float* values = anim.frame(f);
  for (size_t i = 0; i < anim.hierarchy.size(); ++i) {
    const md5::AnimJoint& j = anim.hierarchy[i];
    float c[6] = {anim.baseframe[i].position.x,    anim.baseframe[i].position.y,    anim.baseframe[i].position.z,
                  anim.baseframe[i].orientation.x, anim.baseframe[i].orientation.y, anim.baseframe[i].orientation.z};
    int k = j.start;
    for (int b = 0; b < 6; ++b)
      if (j.flags & (1 << b)) c[b] = values[k++];
    out.insert(out.end(), c, c + 6);
  }
  return out;
}

TEST(SoldierRig, JointCountHierarchyAndNames) {
  const md5::MeshFile& mesh = soldier().mesh;
  ASSERT_GE(mesh.joints.size(), 60u);
  ASSERT_LE(mesh.joints.size(), 100u);
  EXPECT_EQ(mesh.joints[0].name, "origin");
  EXPECT_LT(mesh.joints[0].parent, 0);
  std::set<std::string> names;
  for (size_t i = 0; i < mesh.joints.size(); ++i) {
    const md5::MeshJoint& j = mesh.joints[i];
    EXPECT_TRUE(names.insert(j.name).second) << "duplicate joint " << j.name;
    if (i > 0) {
      EXPECT_GE(j.parent, 0) << j.name << ": joint 0 must be the only root";
      EXPECT_LT(j.parent, static_cast<int>(i)) << j.name << ": parents precede children";
    }
    // A proper unit quaternion: x^2 + y^2 + z^2 <= 1.
    EXPECT_LE(glm::dot(j.orientation, j.orientation), 1.0f + 1e-6f) << j.name;
  }
  for (const char* n : {"pelvis", "spine1",   "spine2",   "spine3",       "neck",       "head",       "jaw",
                        "helmet", "backpack", "rifle",    "rifle_muzzle", "clavicle_l", "upperarm_l", "forearm_l",
                        "hand_l", "index1_l", "index2_l", "index3_l",     "thumb3_r",   "thigh_r",    "shin_r",
                        "foot_r", "toe_r",    "thigh_l",  "toe_l"})
    EXPECT_TRUE(names.count(n)) << "missing joint " << n;
}

TEST(SoldierMesh, CountsAndWeights) {
  const md5::MeshFile& mesh = soldier().mesh;
  ASSERT_GE(mesh.meshes.size(), 4u);
  size_t verts = 0;
  std::map<int, int> weight_histogram;
  for (const md5::MeshPart& part : mesh.meshes) {
    EXPECT_EQ(part.shader.rfind("models/guff/soldier/", 0), 0u) << part.shader;
    verts += part.vertices.size();
    for (const md5::MeshVertex& v : part.vertices) {
      ASSERT_GE(v.weight_count, 1);
      ASSERT_LE(v.weight_count, 4);
      ASSERT_LE(static_cast<size_t>(v.weight_start + v.weight_count), part.weights.size());
      ++weight_histogram[v.weight_count];
      float sum = 0.0f;
      for (int k = 0; k < v.weight_count; ++k) {
        const md5::MeshWeight& w = part.weights[static_cast<size_t>(v.weight_start + k)];
        EXPECT_GT(w.bias, 0.0f);
        ASSERT_GE(w.joint, 0);
        ASSERT_LT(w.joint, static_cast<int>(mesh.joints.size()));
        sum += w.bias;
      }
      EXPECT_NEAR(sum, 1.0f, 1e-5f);
      EXPECT_GE(v.uv.x, 0.0f);
      EXPECT_LE(v.uv.x, 1.0f);
      EXPECT_GE(v.uv.y, 0.0f);
      EXPECT_LE(v.uv.y, 1.0f);
    }
    for (const auto& t : part.triangles)
      for (const int i : t) {
        ASSERT_GE(i, 0);
        ASSERT_LT(i, static_cast<int>(part.vertices.size()));
      }
  }
  EXPECT_GE(verts, 3000u);
  EXPECT_LE(verts, 5000u);
  // Smooth skinning: plenty of vertices blend two or more joints.
  EXPECT_GT(weight_histogram[2] + weight_histogram[3] + weight_histogram[4], static_cast<int>(verts / 10));
}

TEST(SoldierMesh, BindPoseSkinningReproducesBuiltPositions) {
  const SampleCharacter& s = soldier();
  ASSERT_EQ(s.bind_positions.size(), s.mesh.meshes.size());
  const std::vector<Transform> bind = bind_pose(s.mesh);
  Aabb box;
  for (size_t m = 0; m < s.mesh.meshes.size(); ++m) {
    const md5::MeshPart& part = s.mesh.meshes[m];
    ASSERT_EQ(s.bind_positions[m].size(), part.vertices.size());
    float worst = 0.0f;
    for (size_t i = 0; i < part.vertices.size(); ++i) {
      const Vec3 p = skin(part, part.vertices[i], bind);
      worst = std::max(worst, glm::length(p - s.bind_positions[m][i]));
      box.add(p);
    }
    EXPECT_LT(worst, 1e-3f) << part.name;
  }
  // ~72 units tall, standing on the floor, facing +X (the rifle points forward).
  EXPECT_NEAR(box.max.z, 72.0f, 2.0f);
  EXPECT_NEAR(box.min.z, 0.0f, 0.5f);
  EXPECT_GT(box.max.x, 15.0f);
  EXPECT_LT(box.size().y, 30.0f);
}

TEST(SoldierMesh, TrianglesAreClockwiseFront) {
  const SampleCharacter& s = soldier();
  for (size_t m = 0; m < s.mesh.meshes.size(); ++m) {
    const md5::MeshPart& part = s.mesh.meshes[m];
    const std::vector<Vec3>& p = s.bind_positions[m];
    Vec3 centre(0.0f);
    for (const Vec3& v : p) centre += v;
    centre /= static_cast<float>(p.size());
    // With the right-hand rule, (b - a) x (c - a) must point inward: towards the centre for the
    // majority of triangles, and a negative signed volume for the closed parts.
    int inward = 0;
    double volume = 0.0;
    for (const auto& t : part.triangles) {
      const Vec3 a = p[static_cast<size_t>(t[0])], b = p[static_cast<size_t>(t[1])], c = p[static_cast<size_t>(t[2])];
      const Vec3 n = glm::cross(b - a, c - a);
      if (glm::dot(n, centre - (a + b + c) / 3.0f) > 0.0f) ++inward;
      volume += static_cast<double>(glm::dot(a, glm::cross(b, c))) / 6.0;
    }
    EXPECT_GT(inward, static_cast<int>(part.triangles.size()) / 2) << part.name;
    EXPECT_LT(volume, 0.0) << part.name;
  }
}

TEST(SoldierClips, AllClipsPresentAndCompatible) {
  for (const char* n : {"idle", "walk", "run", "attack", "pain", "death", "alert"})
    EXPECT_NE(find_clip(n), nullptr) << "missing clip " << n;
  for (const SampleClip& c : soldier().clips) {
    SCOPED_TRACE(c.name);
    const md5::AnimFile& a = c.anim;
    EXPECT_EQ(md5::check_compatible(soldier().mesh, a), "");
    EXPECT_EQ(a.frame_rate, 24);
    EXPECT_GT(a.num_frames, 1);
    EXPECT_EQ(a.bounds.size(), static_cast<size_t>(a.num_frames));
    EXPECT_EQ(a.components.size(), static_cast<size_t>(a.num_frames * a.num_animated_components));
    // id layout: consecutive start indices in joint order, flagged joints only.
    int next = 0;
    for (const md5::AnimJoint& j : a.hierarchy) {
      if (j.flags == 0) continue;
      EXPECT_EQ(j.start, next) << j.name;
      next += std::popcount(static_cast<unsigned>(j.flags));
    }
    EXPECT_EQ(next, a.num_animated_components);
    // Baseframe = frame 0, and every flagged component really moves.
    const std::vector<float> f0 = full_frame(a, 0);
    for (size_t i = 0; i < a.hierarchy.size(); ++i)
      for (int b = 0; b < 6; ++b) {
        const float base = b < 3 ? a.baseframe[i].position[b] : a.baseframe[i].orientation[b - 3];
        EXPECT_EQ(f0[i * 6 + static_cast<size_t>(b)], base) << a.hierarchy[i].name;
        if (!(a.hierarchy[i].flags & (1 << b))) continue;
        float moved = 0.0f;
        for (int f = 1; f < a.num_frames; ++f)
          moved = std::max(moved, std::fabs(full_frame(a, f)[i * 6 + static_cast<size_t>(b)] - base));
        EXPECT_GT(moved, 1e-5f) << a.hierarchy[i].name << " component " << b;
      }
  }
}

TEST(SoldierClips, DurationsAndLooping) {
  const std::map<std::string, std::pair<float, bool>> expected = {
      {"idle", {2.0f, true}},  {"walk", {1.0f, true}},   {"run", {0.67f, true}},   {"attack", {1.5f, false}},
      {"pain", {0.6f, false}}, {"death", {1.5f, false}}, {"alert", {0.8f, false}},
  };
  for (const auto& [name, e] : expected) {
    const SampleClip* c = find_clip(name);
    ASSERT_NE(c, nullptr) << name;
    const float seconds = static_cast<float>(c->anim.num_frames - 1) / static_cast<float>(c->anim.frame_rate);
    EXPECT_NEAR(seconds, e.first, 0.05f) << name;
    EXPECT_EQ(c->cycles, e.second) << name;
  }
}

TEST(SoldierClips, LoopsCloseExceptRootTranslation) {
  for (const SampleClip& c : soldier().clips) {
    if (!c.cycles) continue;
    SCOPED_TRACE(c.name);
    const std::vector<float> first = full_frame(c.anim, 0);
    const std::vector<float> last = full_frame(c.anim, c.anim.num_frames - 1);
    ASSERT_EQ(first.size(), last.size());
    for (size_t k = 3; k < first.size(); ++k)  // skip joint 0's Tx Ty Tz
      EXPECT_EQ(std::bit_cast<uint32_t>(first[k]), std::bit_cast<uint32_t>(last[k]))
          << c.anim.hierarchy[k / 6].name << " component " << k % 6;
  }
}

TEST(SoldierClips, WalkAndRunMoveForward) {
  for (const auto& [name, speed] : {std::pair<const char*, float>{"walk", 60.0f}, {"run", 180.0f}}) {
    const SampleClip* c = find_clip(name);
    ASSERT_NE(c, nullptr);
    const md5::AnimFile& a = c->anim;
    const float seconds = static_cast<float>(a.num_frames - 1) / static_cast<float>(a.frame_rate);
    EXPECT_EQ(a.baseframe[0].position, Vec3(0.0f)) << "root motion starts at the origin";
    const std::vector<float> last = full_frame(a, a.num_frames - 1);
    EXPECT_NEAR(last[0], speed * seconds, 1e-3f) << name << ": total delta along +X";
    EXPECT_NEAR(last[1], 0.0f, 1e-4f);
    EXPECT_NEAR(last[2], 0.0f, 1e-4f);
    // Monotonic progress.
    float prev = -1.0f;
    for (int f = 0; f < a.num_frames; ++f) {
      const float x = full_frame(a, f)[0];
      EXPECT_GT(x, prev);
      prev = x;
    }
    // The legs swing in opposition: at a quarter cycle one foot is ahead and the other behind.
    const int quarter = (a.num_frames - 1) / 4;
    const std::vector<Transform> pose = frame_pose(a, quarter);
    const auto at = [&](const char* j) {
      for (size_t i = 0; i < a.hierarchy.size(); ++i)
        if (a.hierarchy[i].name == j) return pose[i].translation - pose[0].translation;
      return Vec3(0.0f);
    };
    EXPECT_LT((at("foot_l").x - at("pelvis").x) * (at("foot_r").x - at("pelvis").x), 0.0f) << name;
    EXPECT_LT((at("forearm_l").x - at("spine3").x) * (at("foot_l").x - at("pelvis").x), 0.0f)
        << name << ": the left arm (elbow) counter-swings the left leg";
  }
}

TEST(SoldierClips, BoundsAreTheSkinnedVertices) {
  for (const SampleClip& c : soldier().clips) {
    SCOPED_TRACE(c.name);
    for (int f = 0; f < c.anim.num_frames; f += std::max(1, c.anim.num_frames / 4)) {
      const std::vector<Transform> pose = frame_pose(c.anim, f);
      Aabb box;
      for (const md5::MeshPart& part : soldier().mesh.meshes)
        for (const md5::MeshVertex& v : part.vertices) box.add(skin(part, v, pose));
      const Aabb& stored = c.anim.bounds[static_cast<size_t>(f)];
      EXPECT_LT(glm::length(box.min - stored.min), 1e-3f) << "frame " << f;
      EXPECT_LT(glm::length(box.max - stored.max), 1e-3f) << "frame " << f;
      // Nobody sinks into the floor or flies away.
      EXPECT_GT(stored.min.z, -1.5f) << "frame " << f;
      EXPECT_LT(stored.max.z, 76.0f) << "frame " << f;
    }
  }
}

TEST(SoldierClips, DeathEndsOnTheGround) {
  const SampleClip* c = find_clip("death");
  ASSERT_NE(c, nullptr);
  EXPECT_LT(c->anim.bounds.back().max.z, 30.0f);
  const std::vector<float> a = full_frame(c->anim, c->anim.num_frames - 2);
  const std::vector<float> b = full_frame(c->anim, c->anim.num_frames - 1);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-4f) << "it stays down";
}

TEST(SoldierDeterminism, SameTextEveryCall) {
  const SampleCharacter again = make_soldier();
  EXPECT_EQ(md5::write_mesh(again.mesh), md5::write_mesh(soldier().mesh));
  ASSERT_EQ(again.clips.size(), soldier().clips.size());
  for (size_t i = 0; i < again.clips.size(); ++i)
    EXPECT_EQ(md5::write_anim(again.clips[i].anim), md5::write_anim(soldier().clips[i].anim)) << again.clips[i].name;
}

TEST(SoldierFiles, WriteSoldierWritesFilesThatLoadBack) {
  const std::string dir = test::temp_dir("soldier") + "/nested/dir";
  auto written = write_soldier(dir);
  ASSERT_TRUE(written.ok()) << written.error().to_string();
  ASSERT_EQ(written->size(), soldier().clips.size() + 1);
  EXPECT_EQ(std::filesystem::path((*written)[0]).filename(), "soldier.md5mesh");
  auto mesh = md5::load_mesh((*written)[0]);
  ASSERT_TRUE(mesh.ok()) << mesh.error().to_string();
  EXPECT_EQ(md5::write_mesh(*mesh), md5::write_mesh(soldier().mesh)) << "bit-exact round trip";
  for (size_t i = 0; i < soldier().clips.size(); ++i) {
    const std::string& path = (*written)[i + 1];
    EXPECT_EQ(std::filesystem::path(path).filename(), soldier().clips[i].name + ".md5anim");
    auto anim = md5::load_anim(path);
    ASSERT_TRUE(anim.ok()) << anim.error().to_string();
    EXPECT_EQ(md5::check_compatible(*mesh, *anim), "");
    EXPECT_EQ(md5::write_anim(*anim), md5::write_anim(soldier().clips[i].anim)) << path;
    EXPECT_EQ(test::read_file(path), md5::write_anim(soldier().clips[i].anim));
  }
}

TEST(SoldierFiles, UnwritableDirectoryIsAnError) {
  const std::string dir = test::temp_dir("soldier-bad");
  const std::string blocker = dir + "/file";
  { std::ofstream(blocker) << "x"; }
  auto written = write_soldier(blocker + "/sub");
  EXPECT_FALSE(written.ok());
}

}  // namespace
}  // namespace guff::sample
