#pragma once
// The tiny character type of the replicated-state golden vectors (tests/data/wire/state/): two
// joints, two hand-written clips, three sequences (one clip played by two of them). Made in code
// from fixed numbers so the vectors never move unless the encoding does.
#include <gtest/gtest.h>

#include <memory>

#include "guff/rig/clip.h"
#include "guff/rig/skeleton.h"
#include "guff/world/character_type.h"

namespace guff::test {

inline std::shared_ptr<const Skeleton> tiny_skeleton() {
  md5::MeshFile m;
  m.joints = {{"root", -1, Vec3(0.0f), Vec3(0.0f)}, {"tip", 0, Vec3(10.0f, 0.0f, 0.0f), Vec3(0.0f, 0.0f, 0.25f)}};
  auto s = Skeleton::build(m, "tiny.md5mesh");
  EXPECT_TRUE(s.ok()) << s.error().to_string();
  return s.ok() ? *s : nullptr;
}

// "sway": 3 frames; the root moves along X (tx animated), the tip turns about Z (qz animated).
// "hold": 2 frames, nothing animated: the base pose throughout.
inline md5::AnimFile tiny_anim(bool sway) {
  md5::AnimFile a;
  a.frame_rate = 24;
  a.num_frames = sway ? 3 : 2;
  a.hierarchy = {{"root", -1, sway ? md5::kTx : 0, 0}, {"tip", 0, sway ? md5::kQz : 0, sway ? 1 : 0}};
  a.baseframe = {{Vec3(1.0f, 2.0f, 0.5f), Vec3(0.0f)}, {Vec3(10.0f, 0.0f, 0.0f), Vec3(0.0f, 0.0f, 0.25f)}};
  a.num_animated_components = sway ? 2 : 0;
  if (sway) a.components = {1.0f, 0.0f, 3.5f, 0.25f, 6.0f, -0.125f};
  for (int f = 0; f < a.num_frames; ++f)
    a.bounds.push_back(Aabb{Vec3(-1.0f, -2.0f, 0.0f), Vec3(12.0f + float(f), 2.0f, 3.0f)});
  return a;
}

inline std::shared_ptr<const world::CharacterType> tiny_type() {
  static const std::shared_ptr<const world::CharacterType> type = [] {
    const auto skeleton = tiny_skeleton();
    auto sway = Clip::build(tiny_anim(true), *skeleton, "sway");
    auto hold = Clip::build(tiny_anim(false), *skeleton, "hold");
    EXPECT_TRUE(sway.ok() && hold.ok());
    world::CharacterTypeSpec spec;
    spec.name = "tiny";
    spec.model.skeleton = skeleton;
    spec.sequences = {{"sway", *sway, {1, 2}, true, true},
                      {"hold", *hold, {3}, false, false},
                      {"sway_once", *sway, {0, 0}, false, false}};
    spec.fsm.settings.fps_ref = 60.0;
    auto t = world::CharacterType::build(spec);
    EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().to_string());
    return t.ok() ? *t : nullptr;
  }();
  return type;
}

}  // namespace guff::test
