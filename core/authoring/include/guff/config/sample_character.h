#pragma once
// The built-in soldier's character configuration, made by the tuning code (uniformity + cubic
// evolution on every clip) with the paper's FSM (fig. 7) and transitions chosen to be clean: every
// deterministic blend ends exactly when its current sequence does and starts after any blend into
// that sequence has finished; non-deterministic blends never let the current cycle.

#include <string>

#include "guff/base/result.h"
#include "guff/config/v1/character.pb.h"
#include "guff/sample/soldier.h"

namespace guff::config {

// The configuration for `soldier` as `guff sample` writes it: mesh "soldier.md5mesh" and
// "<clip>.md5anim" beside the JSON file. Fails only if the soldier's own data does not build.
Result<v1::Character> make_sample_character(const sample::SampleCharacter& soldier);

// make_soldier() + make_sample_character(), written as dir/soldier.character.json. Returns the path.
Result<std::string> write_sample_character(const sample::SampleCharacter& soldier, const std::string& dir);

}  // namespace guff::config
