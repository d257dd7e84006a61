#include "guff/base/json.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace guff {
namespace {

// The shortest text that reads back to the same float or double; null for NaN and infinities
// (JSON has no literal for them).
template <class F>
void append_floating(std::string& out, F f) {
  if (!std::isfinite(f)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);
  out.append(buf, r.ptr);
}

}  // namespace

void append_json_string(std::string& out, std::string_view s) {
  out += '"';
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    const auto escape = std::find_if(std::begin(kJsonEscapes), std::end(kJsonEscapes),
                                     [&](const JsonEscape& e) { return e.character == ch && e.letter != '/'; });
    if (escape != std::end(kJsonEscapes)) {
      out += '\\';
      out += escape->letter;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;  // UTF-8 passes through; MD5 names may hold any byte >= 0x80
    }
  }
  out += '"';
}

void JsonWriter::separate() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) out_ += ',';
    first_.back() = false;
  }
}

JsonWriter& JsonWriter::scalar(std::string_view text) {
  separate();
  out_ += text;
  return *this;
}

JsonWriter& JsonWriter::open(char bracket) {
  separate();
  out_ += bracket;
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::close(char bracket) {
  out_ += bracket;
  first_.pop_back();
  return *this;
}

JsonWriter& JsonWriter::begin_object() { return open('{'); }
JsonWriter& JsonWriter::end_object() { return close('}'); }
JsonWriter& JsonWriter::begin_array() { return open('['); }
JsonWriter& JsonWriter::end_array() { return close(']'); }

JsonWriter& JsonWriter::key(std::string_view k) {
  separate();
  append_json_string(out_, k);
  out_ += ':';
  after_key_ = true;
  return *this;
}

JsonWriter& JsonWriter::value(std::string_view s) {
  separate();
  append_json_string(out_, s);
  return *this;
}

JsonWriter& JsonWriter::value(double d) {
  separate();
  append_floating(out_, d);
  return *this;
}

JsonWriter& JsonWriter::value(float f) {
  separate();
  append_floating(out_, f);
  return *this;
}

JsonWriter& JsonWriter::value(int i) { return value(static_cast<long long>(i)); }
JsonWriter& JsonWriter::value(long long i) { return scalar(std::to_string(i)); }
JsonWriter& JsonWriter::value(unsigned long long i) { return scalar(std::to_string(i)); }
JsonWriter& JsonWriter::value(bool b) { return scalar(b ? "true" : "false"); }
JsonWriter& JsonWriter::null() { return scalar("null"); }

JsonWriter& JsonWriter::value(const Vec2& v) { return begin_array().value(v.x).value(v.y).end_array(); }
JsonWriter& JsonWriter::value(const Vec3& v) { return begin_array().value(v.x).value(v.y).value(v.z).end_array(); }
JsonWriter& JsonWriter::value(const Quat& q) {
  return begin_array().value(q.x).value(q.y).value(q.z).value(q.w).end_array();
}

}  // namespace guff
