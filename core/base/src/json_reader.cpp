// guff/base/json_reader.h.
#include "guff/base/json_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "guff/base/json.h"

namespace guff {

size_t utf8_sequence_length(std::string_view s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;  // the allowed range of the second byte (RFC 3629 table)
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;       // no overlong forms
    else if (c == 0xED) hi = 0x9F;  // no UTF-16 surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;       // no overlong forms
    else if (c == 0xF4) hi = 0x8F;  // nothing past U+10FFFF
  } else {
    return 0;  // a continuation byte, C0/C1 (overlong) or F5..FF
  }
  if (i + n > s.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  return n;
}

bool valid_utf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const size_t n = utf8_sequence_length(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

const JsonMember* JsonValue::find(std::string_view key) const {
  for (const JsonMember& m : members)
    if (m.key == key) return &m;
  return nullptr;
}

namespace {

class Reader {
 public:
  Reader(std::string_view text, const std::string& file, const JsonReadOptions& options)
      : s_(text), file_(file), max_depth_(options.max_depth) {}

  Result<JsonValue> document(std::string* error_path) {
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") i_ = line_start_ = counted_at_ = 3;  // a BOM is skipped, not counted
    JsonValue v;
    skip_space();
    bool ok = value(v, 0);
    if (ok) {
      skip_space();
      if (i_ < s_.size())
        ok = utf8_sequence_length(s_, i_) == 0 ? invalid_utf8() : fail("unexpected text after the JSON value");
    }
    if (ok) return v;
    if (error_path) *error_path = path_;
    return error_;
  }

 private:
  // The column of i_: code points since the line start, counted on from the last position asked
  // for (values are visited in file order, so the whole text is counted about once).
  int column() {
    if (counted_at_ < line_start_ || counted_at_ > i_) {
      counted_at_ = line_start_;
      counted_ = 0;
    }
    for (; counted_at_ < i_; ++counted_at_)
      if ((static_cast<unsigned char>(s_[counted_at_]) & 0xC0) != 0x80) ++counted_;
    return counted_ + 1;
  }
  bool fail(const std::string& message) {
    error_ = Error{file_, line_, column(), "invalid JSON: " + message};
    return false;
  }
  bool at_end() const { return i_ >= s_.size(); }
  char peek() const { return s_[i_]; }

  // "'x'" for what is at i_ (the whole character when it is a multi-byte one), or an error when
  // the bytes there are not UTF-8.
  bool unexpected(const std::string& expected) {
    const unsigned char c = static_cast<unsigned char>(peek());
    if (c < 0x20 || c == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "U+%04X", static_cast<unsigned>(c));
      return fail(expected + ", got the control character " + buf);
    }
    const size_t n = utf8_sequence_length(s_, i_);
    if (n == 0) return invalid_utf8();
    return fail(expected + ", got '" + std::string(s_.substr(i_, n)) + "'");
  }
  bool invalid_utf8() {
    char buf[8];
    std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(peek())));
    return fail(std::string("invalid UTF-8 (byte ") + buf + ")");
  }

  void skip_space() {
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (c == '\n') {
        ++i_;
        ++line_;
        line_start_ = i_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++i_;
      } else {
        break;
      }
    }
  }

  bool value(JsonValue& out, int depth) {
    out.line = line_;
    out.column = column();
    if (at_end()) return fail("expected a value, got the end of the file");
    const char c = peek();
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      out.type = JsonValue::Type::kString;
      return string(out.text);
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      out.type = JsonValue::Type::kNumber;
      return number(out);
    }
    for (const auto& [word, type, b] :
         {std::tuple{"true", JsonValue::Type::kBool, true}, std::tuple{"false", JsonValue::Type::kBool, false},
          std::tuple{"null", JsonValue::Type::kNull, false}}) {
      const std::string_view w(word);
      if (s_.substr(i_, w.size()) == w) {
        i_ += w.size();
        out.type = type;
        out.boolean = b;
        return true;
      }
    }
    return unexpected("expected a value");
  }

  bool too_deep() { return fail("nested deeper than " + std::to_string(max_depth_) + " levels"); }

  // On an error inside a member or an item, the path is built while the calls unwind.
  void inside_key(const std::string& key) {
    path_ = path_.empty() || path_[0] == '[' ? key + path_ : key + "." + path_;
  }
  void inside_item(size_t index) {
    path_ = "[" + std::to_string(index) + "]" + (path_.empty() || path_[0] == '[' ? "" : ".") + path_;
  }

  bool object(JsonValue& out, int depth) {
    if (const Next n = enter(out, JsonValue::Type::kObject, '}', depth); n != Next::kMore) return n == Next::kEnd;
    while (true) {
      skip_space();
      JsonMember m;
      m.line = line_;
      m.column = column();
      if (at_end() || peek() != '"') return fail("expected a string key");
      if (!string(m.key)) return false;
      for (const JsonMember& other : out.members) {
        if (other.key == m.key) {
          std::string quoted;
          append_json_string(quoted, m.key);
          error_ = Error{file_, m.line, m.column,
                         "duplicate key " + quoted + " (first at line " + std::to_string(other.line) + ")"};
          return false;
        }
      }
      skip_space();
      if (at_end() || peek() != ':') return fail("expected ':' after the key");
      ++i_;
      skip_space();
      if (!value(m.value, depth + 1)) {
        inside_key(m.key);
        return false;
      }
      out.members.push_back(std::move(m));
      if (const Next n = after_item('}'); n != Next::kMore) return n == Next::kEnd;
    }
  }

  bool array(JsonValue& out, int depth) {
    if (const Next n = enter(out, JsonValue::Type::kArray, ']', depth); n != Next::kMore) return n == Next::kEnd;
    while (true) {
      skip_space();
      JsonValue item;
      if (!value(item, depth + 1)) {
        inside_item(out.items.size());
        return false;
      }
      out.items.push_back(std::move(item));
      if (const Next n = after_item(']'); n != Next::kMore) return n == Next::kEnd;
    }
  }

  // Enters the object or array whose bracket is at i_: kEnd when `close` follows at once (an empty
  // one; consumed), kMore when members or items follow, kFailed when it is nested too deep.
  enum class Next { kMore, kEnd, kFailed };
  Next enter(JsonValue& out, JsonValue::Type type, char close, int depth) {
    if (depth >= max_depth_) {
      too_deep();
      return Next::kFailed;
    }
    out.type = type;
    ++i_;
    skip_space();
    if (!at_end() && peek() == close) {
      ++i_;
      return Next::kEnd;
    }
    return Next::kMore;
  }

  // After an object member or an array item: ',' (kMore), the closing `close` (kEnd), both
  // consumed; anything else fails (kFailed).
  Next after_item(char close) {
    skip_space();
    if (!at_end() && (peek() == ',' || peek() == close)) {
      const bool more = peek() == ',';
      ++i_;
      return more ? Next::kMore : Next::kEnd;
    }
    const std::string expected = std::string("expected ',' or '") + close + "'";
    if (at_end()) fail(expected + ", got the end of the file");
    else unexpected(expected);
    return Next::kFailed;
  }


  static int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }

  bool hex4(uint32_t& out) {
    out = 0;
    for (int k = 0; k < 4; ++k) {
      const int d = at_end() ? -1 : hex_digit(peek());
      if (d < 0) return fail("\\u needs four hex digits");
      out = out * 16u + static_cast<uint32_t>(d);
      ++i_;
    }
    return true;
  }

  static void append_utf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  bool string(std::string& out) {
    ++i_;  // '"'
    while (true) {
      if (at_end()) return fail("unterminated string");
      const char c = peek();
      if (c == '"') {
        ++i_;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return fail("control character in a string (escape it)");
      if (static_cast<unsigned char>(c) >= 0x80) {
        const size_t n = utf8_sequence_length(s_, i_);
        if (n == 0) return invalid_utf8();
        out.append(s_.substr(i_, n));
        i_ += n;
        continue;
      }
      if (c != '\\') {
        out += c;
        ++i_;
        continue;
      }
      const size_t escape = i_;
      ++i_;
      if (at_end()) return fail("unterminated string");
      const char e = peek();
      ++i_;
      const auto simple = std::find_if(std::begin(kJsonEscapes), std::end(kJsonEscapes),
                                       [&](const JsonEscape& x) { return x.letter == e; });
      if (simple != std::end(kJsonEscapes)) {
        out += simple->character;
        continue;
      }
      switch (e) {
        case 'u': {
          uint32_t cp = 0;
          if (!hex4(cp)) return false;
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            uint32_t low = 0;
            if (s_.substr(i_, 2) != "\\u") {
              i_ = escape;
              return fail("a high surrogate must be followed by \\u and a low one");
            }
            i_ += 2;
            if (!hex4(low)) return false;
            if (low < 0xDC00 || low > 0xDFFF) {
              i_ = escape;
              return fail("a high surrogate must be followed by a low one");
            }
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            i_ = escape;
            return fail("a low surrogate without a high one");
          }
          append_utf8(out, cp);
          break;
        }
        default:
          i_ = escape + 1;
          if (static_cast<unsigned char>(e) >= 0x80 || static_cast<unsigned char>(e) < 0x20)
            return fail("unknown escape after '\\'");
          return fail(std::string("unknown escape '\\") + e + "'");
      }
    }
  }

  bool number(JsonValue& out) {
    const size_t start = i_;
    auto digits = [&] {
      const size_t from = i_;
      while (!at_end() && peek() >= '0' && peek() <= '9') ++i_;
      return i_ - from;
    };
    if (peek() == '-') ++i_;
    if (!at_end() && peek() == '0') {
      ++i_;
    } else if (digits() == 0) {
      return fail("a number needs digits");
    }
    if (!at_end() && peek() == '.') {
      ++i_;
      if (digits() == 0) return fail("a number needs digits after '.'");
    }
    if (!at_end() && (peek() == 'e' || peek() == 'E')) {
      ++i_;
      if (!at_end() && (peek() == '+' || peek() == '-')) ++i_;
      if (digits() == 0) return fail("a number needs digits in its exponent");
    }
    const char* first = s_.data() + start;
    const char* last = s_.data() + i_;
    const auto [end, ec] = std::from_chars(first, last, out.number);
    if (ec != std::errc() || end != last || !std::isfinite(out.number)) {
      i_ = start;
      return fail("number out of range");
    }
    out.text.assign(first, last);
    return true;
  }

  std::string_view s_;
  const std::string& file_;
  const int max_depth_;
  size_t i_ = 0;
  int line_ = 1;
  size_t line_start_ = 0;
  size_t counted_at_ = 0;  // column() has counted the code points of [line_start_, counted_at_)
  int counted_ = 0;
  Error error_;
  std::string path_;
};

// Whether the number's text has a fraction or an exponent (then it is not an integer, even "1.0").
bool integer_text(const JsonValue& v) { return v.text.find_first_of(".eE") == std::string::npos; }

}  // namespace

Result<JsonValue> read_json(std::string_view text, const std::string& file, const JsonReadOptions& options,
                            std::string* error_path) {
  return Reader(text, file, options).document(error_path);
}

JsonInteger json_integer(const JsonValue& v, int64_t min, int64_t max, int64_t& out) {
  if (v.type != JsonValue::Type::kNumber) return JsonInteger::kNotANumber;
  if (v.text.empty()) {  // built in code: only the double is known
    if (v.number != std::floor(v.number)) return JsonInteger::kNotAnInteger;
    if (!(v.number >= -0x1p63 && v.number < 0x1p63)) return JsonInteger::kOutOfRange;
    const auto n = static_cast<int64_t>(v.number);
    if (n < min || n > max) return JsonInteger::kOutOfRange;
    out = n;
    return JsonInteger::kOk;
  }
  if (!integer_text(v)) return JsonInteger::kNotAnInteger;
  int64_t n = 0;
  const auto [end, ec] = std::from_chars(v.text.data(), v.text.data() + v.text.size(), n);
  if (ec == std::errc::result_out_of_range) return JsonInteger::kOutOfRange;
  if (ec != std::errc() || end != v.text.data() + v.text.size()) return JsonInteger::kNotAnInteger;
  if (n < min || n > max) return JsonInteger::kOutOfRange;
  out = n;
  return JsonInteger::kOk;
}

JsonInteger json_unsigned(const JsonValue& v, uint64_t max, uint64_t& out) {
  if (v.type != JsonValue::Type::kNumber) return JsonInteger::kNotANumber;
  if (v.text.empty()) {
    if (v.number != std::floor(v.number)) return JsonInteger::kNotAnInteger;
    if (!(v.number >= 0.0 && v.number < 0x1p64)) return JsonInteger::kOutOfRange;
    const auto n = static_cast<uint64_t>(v.number);
    if (n > max) return JsonInteger::kOutOfRange;
    out = n;
    return JsonInteger::kOk;
  }
  if (!integer_text(v)) return JsonInteger::kNotAnInteger;
  if (v.text == "-0") {
    out = 0;
    return JsonInteger::kOk;
  }
  if (v.text[0] == '-') return JsonInteger::kOutOfRange;
  uint64_t n = 0;
  const auto [end, ec] = std::from_chars(v.text.data(), v.text.data() + v.text.size(), n);
  if (ec == std::errc::result_out_of_range) return JsonInteger::kOutOfRange;
  if (ec != std::errc() || end != v.text.data() + v.text.size()) return JsonInteger::kNotAnInteger;
  if (n > max) return JsonInteger::kOutOfRange;
  out = n;
  return JsonInteger::kOk;
}

std::string format_json_number(double d) {
  char buf[64];
  const bool whole = d == std::floor(d) && std::fabs(d) < 1e15;
  const auto r = whole ? std::to_chars(buf, buf + sizeof buf, d, std::chars_format::fixed)
                       : std::to_chars(buf, buf + sizeof buf, d);
  return std::string(buf, r.ptr);
}

std::string describe_json(const JsonValue& v) {
  switch (v.type) {
    case JsonValue::Type::kNull: return "null";
    case JsonValue::Type::kBool: return v.boolean ? "true" : "false";
    case JsonValue::Type::kNumber: return "the number " + (v.text.empty() ? format_json_number(v.number) : v.text);
    case JsonValue::Type::kString: {
      std::string s = "the string ";
      append_json_string(s, v.text);
      return s;
    }
    case JsonValue::Type::kArray: return "an array";
    case JsonValue::Type::kObject: return "an object";
  }
  return "?";
}

}  // namespace guff
