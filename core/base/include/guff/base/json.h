#pragma once
// JsonWriter: a small streaming JSON writer for the CLI's machine-readable outputs.
// Floats are written in the shortest form that reads back to the same float; NaN and infinities
// (not representable in JSON) are written as null.

#include <string>
#include <string_view>
#include <vector>

#include "guff/base/math.h"

namespace guff {

class JsonWriter {
 public:
  explicit JsonWriter(std::string& out) : out_(out) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(std::string_view k);  // inside an object, before each value

  JsonWriter& value(std::string_view s);
  JsonWriter& value(const char* s) { return value(std::string_view(s)); }
  JsonWriter& value(double d);
  JsonWriter& value(float f);
  JsonWriter& value(int i);
  JsonWriter& value(long long i);
  JsonWriter& value(unsigned long long i);
  JsonWriter& value(unsigned i) { return value(static_cast<unsigned long long>(i)); }
  JsonWriter& value(long i) { return value(static_cast<long long>(i)); }
  JsonWriter& value(unsigned long i) { return value(static_cast<unsigned long long>(i)); }
  JsonWriter& value(bool b);
  JsonWriter& null();
  JsonWriter& value(const Vec2& v);
  JsonWriter& value(const Vec3& v);
  JsonWriter& value(const Quat& q);  // [x, y, z, w]

  template <typename T>
  JsonWriter& field(std::string_view k, const T& v) {
    key(k);
    return value(v);
  }

 private:
  void separate();
  JsonWriter& scalar(std::string_view text);  // separate(), then the value's text as is
  JsonWriter& open(char bracket);             // '{' or '['
  JsonWriter& close(char bracket);            // '}' or ']'
  std::string& out_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

// Appends s as a quoted, escaped JSON string: the two-character escapes below where one exists
// (but '/', which needs none), \u00XX for the other control characters, every other byte as is.
void append_json_string(std::string& out, std::string_view s);

// JSON's two-character escapes (RFC 8259, section 7): the letter after the backslash and the
// character it stands for. The reader accepts all of them; the writer writes all but "\/".
struct JsonEscape {
  char letter;
  char character;
};
inline constexpr JsonEscape kJsonEscapes[] = {{'"', '"'},  {'\\', '\\'}, {'/', '/'},  {'b', '\b'},
                                              {'f', '\f'}, {'n', '\n'},  {'r', '\r'}, {'t', '\t'}};

}  // namespace guff
