#pragma once
// Loading and writing the character configuration (proto/guff/config/v1/character.proto) as JSON.
//
// Contract: loading never crashes and never accepts silently. The text is read by the strict JSON
// reader (guff/base/json_reader.h) and mapped onto guff.config.v1.Character through the message's
// descriptor, more strictly than Protobuf's own JSON parser:
//   * only the proto field names (snake_case) are fields; "rootMotion" is an unknown field, and
//     unknown fields are errors (with a did-you-mean);
//   * numbers must be JSON numbers ("3" is a string, not a number); integer fields take only
//     integers written as such ("2.0" and "2e0" are not) within the field's range;
//   * enum values by name only, with a did-you-mean on a wrong name;
//   * repeated fields need arrays, messages need objects, strings need strings, booleans true/false;
//   * two members of one oneof (from_state and from_sequence) are an error;
//   * null is an error for every field (leave a field out for its default).
// Every error, also those of the checks after parsing (ranges, unique names, dangling names),
// points at a place in the file: the value in question, its key for an unknown field, or the
// object that lacks a required field:
//   walker.character.json:12:15: sequences[2].segments[3]: must be >= 0
//   walker.character.json:21:40: transitions[1].to: no sequence named "runn" (did you mean "run"?)
// Relative file paths in the configuration are resolved against the folder of the JSON file.

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"
#include "guff/config/v1/character.pb.h"

namespace guff::config {

// One problem at a field of the configuration.
struct FieldError {
  std::string path;     // "sequences[2].segments[7]"; empty for the document as a whole
  std::string message;  // "must be >= 0"
  int line = 0;         // where in the file (1-based); 0 when not known (a configuration built in code)
  int column = 0;
  // "path: message" (without the place).
  std::string to_string() const { return path.empty() ? message : path + ": " + message; }
  // "file:line:col: path: message" (the parts that are not known left out).
  std::string located(std::string_view file) const;
};

// Where each value of a parsed configuration starts: field path ("sequences[2].segments[7]",
// "" for the document) -> line and column.
struct FieldPosition {
  int line = 0, column = 0;
};
using FieldPositions = std::map<std::string, FieldPosition>;

// Gives every error without a place the position of its path in `positions`, or of the nearest
// enclosing value that is there (a missing field: the object that should hold it).
void locate(std::vector<FieldError>& errors, const FieldPositions& positions);

// The Error of a list of problems: the file, line and column of the first, and every problem as
// a line "file:line:col: path: message" (the first without the place, which Error::to_string adds).
Error field_errors_to_error(const std::string& file, const std::vector<FieldError>& errors);

// Parses the JSON (the rules above) into `out`. Errors carry line and column; when `positions`
// is given it receives the position of every value read. On success `out` holds the message.
std::vector<FieldError> parse_character_json(std::string_view json, v1::Character& out,
                                             FieldPositions* positions = nullptr);

// Every check that needs no file: required fields, ranges, unique names, names that refer to
// sequences and states. Empty when valid. The errors have no place (locate gives them one).
std::vector<FieldError> validate_character(const v1::Character& character);

// parse + validate + locate. The Error has the file, line and column of the first problem and
// lists every problem, one per line, each as "file:line:col: path: message".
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
  FieldPositions positions;             // where each value is in the file (for later errors)
};

// Reads, parses and validates the file (no MD5 file is opened; see assets.h for that).
struct CharacterFile {
  std::vector<FieldError> errors;  // empty on success
  LoadedCharacter character;       // meaningful only when errors is empty
};
CharacterFile read_character_file(const std::string& path);
// The same as a Result: the Error carries the file name, the first problem's place and every
// problem (as parse_character).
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
