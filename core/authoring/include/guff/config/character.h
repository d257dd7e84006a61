#pragma once
// Loading and writing the character configuration (proto/guff/config/v1/character.proto) as JSON.
//
// Contract: loading never crashes and never accepts silently: unknown fields, wrong types,
// out-of-range values and dangling names are errors that name the file and the field path, e.g.
//   walker.character.json: sequences[2].segments[7]: must be >= 0
//   walker.character.json: transitions[1].to: no sequence named "runn" (did you mean "run"?)
// Relative file paths in the configuration are resolved against the folder of the JSON file.

#include <string>
#include <string_view>
#include <vector>

#include "guff/config/v1/character.pb.h"
#include "guff/base/result.h"

namespace guff::config {

// One problem at a field of the configuration.
struct FieldError {
  std::string path;     // "sequences[2].segments[7]"; empty for the document as a whole
  std::string message;  // "must be >= 0"
  std::string to_string() const { return path.empty() ? message : path + ": " + message; }
};

// Parses Protobuf JSON (unknown fields are errors). Errors come back as FieldErrors (the path when
// Protobuf names one). On success `out` holds the message.
std::vector<FieldError> parse_character_json(std::string_view json, v1::Character& out);

// Every check that needs no file: required fields, ranges, unique names, names that refer to
// sequences and states. Empty when valid.
std::vector<FieldError> validate_character(const v1::Character& character);

// parse + validate; the Error names the file and lists every problem, one per line.
Result<v1::Character> parse_character(std::string_view json, std::string_view file_name);

// The JSON `guff tune plan` writes: two-space indented, proto field names, defaults printed.
std::string character_to_json(const v1::Character& character);
// One sequence in the same style (the plan file `guff tune reduce` writes beside its md5anim).
std::string sequence_to_json(const v1::Sequence& sequence);

struct LoadedCharacter {
  v1::Character config;
  std::string file;                     // the path as given
  std::string dir;                      // its folder ("." when none)
  std::string mesh_path;                // config.mesh resolved against dir
  std::vector<std::string> anim_paths;  // per sequence, anim resolved against dir
};

// Reads, parses and validates the file (no MD5 file is opened; see assets.h for that).
struct CharacterFile {
  std::vector<FieldError> errors;  // empty on success
  LoadedCharacter character;       // meaningful only when errors is empty
};
CharacterFile read_character_file(const std::string& path);
// The same as a Result: the Error carries the file name and every problem.
Result<LoadedCharacter> load_character(const std::string& path);

// `path` when absolute, else dir / path.
std::string resolve_path(const std::string& dir, const std::string& path);

// Defaults of optional fields.
double timing_of(const v1::Sequence& s);          // 1 when unset
double fps_ref_of(const v1::Character& c);        // 60 when unset
double max_jump_risk_of(const v1::Character& c);  // 0.2 when unset

// Index of the sequence / state called `name`, or -1.
int find_sequence(const v1::Character& c, std::string_view name);
int find_state(const v1::Character& c, std::string_view name);

}  // namespace guff::config
