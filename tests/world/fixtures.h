#pragma once
// Small character types for the playback, transition, FSM and world tests: a 4-joint chain
// (tests/support/synthetic.h) with hand-made clips, configured in code.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "guff/config/assets.h"
#include "guff/config/character_type.h"
#include "guff/config/v1/character.pb.h"
#include "guff/rig/clip.h"
#include "guff/rig/model.h"
#include "guff/world/character_type.h"
#include "support/synthetic.h"

namespace guff::test {

// A chain clip: the root moves root_step per keyframe along +X (re-based: starts at 0), every
// joint turns about Z by `spin` per keyframe from `phase`; bounds follow the root.
inline md5::AnimFile chain_anim(int frames, float root_step, float spin, float phase = 0.0f) {
  md5::AnimFile a = make_chain_anim(4, frames, 0.0f);
  a.components.clear();
  a.bounds.clear();
  a.baseframe[0].position = Vec3(0.0f);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < 4; ++j) {
      const Vec3 t = j == 0 ? Vec3(root_step * float(f), 0.0f, 0.0f) : Vec3(10.0f, 0.0f, 0.0f);
      const Vec3 q = md5_from_quat(axis_angle(Vec3(0, 0, 1), 0.1f * float(j) + phase + spin * float(f)));
      for (float c : {t.x, t.y, t.z, q.x, q.y, q.z}) a.components.push_back(c);
    }
    const float x = root_step * float(f);
    a.bounds.push_back(Aabb{Vec3(x - 1.0f, -4.0f, -4.0f), Vec3(x + 30.0f, 4.0f, 4.0f)});
  }
  return a;
}

// Builds a configuration and its assets in memory.
struct ChainBuilder {
  config::v1::Character c;
  std::vector<md5::AnimFile> anims;

  ChainBuilder() {
    c.set_name("chain");
    c.set_mesh("chain.md5mesh");
    c.mutable_fsm()->set_fps_ref(60.0);
  }
  config::v1::Sequence& sequence(const std::string& name, md5::AnimFile anim, std::vector<int> segments, bool cycles,
                                 bool root_motion = false) {
    config::v1::Sequence* s = c.add_sequences();
    s->set_name(name);
    s->set_anim(name + ".md5anim");
    for (int n : segments) s->add_segments(n);
    s->set_cycles(cycles);
    s->set_root_motion(root_motion);
    anims.push_back(std::move(anim));
    return *s;
  }
  void state(const std::string& name, std::vector<std::string> seqs) {
    config::v1::State* s = c.add_states();
    s->set_name(name);
    for (const auto& q : seqs) s->add_sequences(q);
  }
  config::v1::Transition& transition(const std::string& from_state, const std::string& to, const std::string& to_state,
                                     const std::string& event, bool deterministic, int blend, int start = 0) {
    config::v1::Transition* t = c.add_transitions();
    t->set_from_state(from_state);
    t->set_to(to);
    t->set_to_state(to_state);
    t->set_event(event);
    t->set_kind(deterministic ? config::v1::Transition::DETERMINISTIC : config::v1::Transition::NON_DETERMINISTIC);
    t->set_blend_frames(blend);
    if (deterministic) t->set_start_frame(start);
    return *t;
  }
  config::CharacterAssets assets() const {
    config::CharacterAssets a;
    auto model = build_model(make_chain_mesh(4), "chain.md5mesh");
    EXPECT_TRUE(model.ok());
    a.model = *model;
    for (size_t i = 0; i < anims.size(); ++i) {
      auto clip = Clip::build(anims[i], *a.model.skeleton, c.sequences(int(i)).name());
      EXPECT_TRUE(clip.ok()) << clip.error().to_string();
      a.clips.push_back(*clip);
    }
    const auto errors = config::resolve_plans(c, a);
    for (const auto& e : errors) ADD_FAILURE() << e.to_string();
    return a;
  }
  std::shared_ptr<const world::CharacterType> build() const {
    auto t = config::build_character_type(c, assets());
    EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().to_string());
    return t.ok() ? *t : nullptr;
  }
};

// Largest distance between matching joints' model-space positions of two poses.
inline float max_joint_distance(std::span<const Transform> a, std::span<const Transform> b) {
  float d = 0.0f;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i)
    d = std::max(d, glm::length(a[i].translation - b[i].translation));
  return d;
}

}  // namespace guff::test
