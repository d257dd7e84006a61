#pragma once
// A strict JSON reader (RFC 8259) for configuration files: it builds a document tree in which
// every value and every object key remembers its line and column, so the code that interprets the
// tree (guffd's config, character configurations) can point at the exact place of a problem.
// The writer is guff/base/json.h.
//
// Strictness (everything below is an error with the line:column where it happens):
//   * anything RFC 8259 does not allow: comments, trailing commas, single quotes, NaN, leading
//     zeros, "+1", ".5", unescaped control characters in strings, text after the value;
//   * an object holding the same key twice (the message names the first occurrence's line);
//   * bytes that are not well-formed UTF-8, anywhere (overlong forms, encoded surrogates, code
//     points past U+10FFFF, stray continuation bytes);
//   * \u escapes that leave a surrogate alone (a high one needs a low one right after it);
//   * nesting deeper than JsonReadOptions::max_depth arrays/objects;
//   * numbers beyond the range of a double (1e999).
// Accepted: a UTF-8 byte order mark at the very start (skipped; RFC 8259 section 8.1 lets a
// reader ignore it, and editors on some systems write one); CR LF and LF line ends (a CR is
// whitespace, only LF starts a new line).
//
// Positions are 1-based. A column counts characters (UTF-8 code points) from the start of the
// line, the way editors show it; the BOM is not counted.
//
// Numbers keep their source text, so integers are read exactly (json_integer): "1.0" and "1e2"
// are not integers, and int64/uint64 ranges are checked on the text, not on a rounded double.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"

namespace guff {

struct JsonMember;

struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;             // kBool
  double number = 0.0;              // kNumber: the nearest double
  std::string text;                 // kString: the decoded UTF-8; kNumber: the source text ("-1.50e3")
  std::vector<JsonValue> items;     // kArray
  std::vector<JsonMember> members;  // kObject, in file order, keys unique
  int line = 0, column = 0;         // where the value starts (0 when built in code)

  // The member called `key`, or nullptr (objects only).
  const JsonMember* find(std::string_view key) const;
};

struct JsonMember {
  std::string key;
  int line = 0, column = 0;  // of the key's opening quote
  JsonValue value;
};

struct JsonReadOptions {
  int max_depth = 32;  // arrays and objects nested deeper than this are an error
};

// Parses one JSON document. Errors carry `file`, the line and column, and a message starting with
// "invalid JSON: " for syntax (and encoding) errors, or "duplicate key \"k\" (first at line N)".
// When `error_path` is given and reading fails, it receives where in the document the error is,
// as "sequences[2].name" ("" at the top level), so callers can name the field.
Result<JsonValue> read_json(std::string_view text, const std::string& file, const JsonReadOptions& options = {},
                            std::string* error_path = nullptr);

// Reading a number as an exact integer (from its source text).
enum class JsonInteger { kOk, kNotANumber, kNotAnInteger, kOutOfRange };
JsonInteger json_integer(const JsonValue& v, int64_t min, int64_t max, int64_t& out);
JsonInteger json_unsigned(const JsonValue& v, uint64_t max, uint64_t& out);

// "null", "true", "the number 2.5", "the string \"x\"", "an array", "an object": for messages
// such as "expected a number, got the string \"60\"". Numbers are shown as written in the file
// (or, for values built in code, in the shortest form that reads back).
std::string describe_json(const JsonValue& v);

// A number for messages: whole numbers in full ("100000", not "1e+05"), others in the shortest
// form that reads back.
std::string format_json_number(double d);

// Length of the well-formed UTF-8 sequence starting at s[i] (1 for ASCII), 0 when the bytes there
// are not well-formed UTF-8.
size_t utf8_sequence_length(std::string_view s, size_t i);
// Whether all of s is well-formed UTF-8.
bool valid_utf8(std::string_view s);

}  // namespace guff
