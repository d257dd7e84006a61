#pragma once
// The sample soldier's type, built once per test binary (building it runs the planner).
#include <memory>

#include "guff/config/character_type.h"
#include "guff/sample/soldier.h"
#include "guff/world/character_type.h"

namespace guff::test {

inline const sample::SampleCharacter& soldier_data() {
  static const sample::SampleCharacter s = sample::make_soldier();
  return s;
}

inline std::shared_ptr<const world::CharacterType> soldier_type() {
  static const std::shared_ptr<const world::CharacterType> t = [] {
    auto r = config::sample_character_type(soldier_data());
    return r.ok() ? *r : nullptr;
  }();
  return t;
}

}  // namespace guff::test
