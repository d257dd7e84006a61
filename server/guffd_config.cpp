// server/guffd_config.h.
#include "guffd_config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "guff/base/json.h"

namespace guff::server {
namespace {

namespace fs = std::filesystem;

// ---- a strict JSON reader (RFC 8259) that remembers where each value and key starts -----------

struct JsonMember;

struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string text;                  // kString
  std::vector<JsonValue> items;      // kArray
  std::vector<JsonMember> members;   // kObject, in file order
  int line = 0, column = 0;
};

struct JsonMember {
  std::string key;
  int line = 0, column = 0;  // of the key
  JsonValue value;
};

class JsonReader {
 public:
  JsonReader(std::string_view text, std::string file) : s_(text), file_(std::move(file)) {}

  Result<JsonValue> document() {
    JsonValue v;
    skip_space();
    if (!value(v, 0)) return error_;
    skip_space();
    if (i_ < s_.size()) {
      fail("unexpected text after the JSON value");
      return error_;
    }
    return v;
  }

 private:
  static constexpr int kMaxDepth = 32;

  int column() const { return static_cast<int>(i_ - line_start_) + 1; }
  bool fail(const std::string& message) {
    error_ = Error{file_, line_, column(), "invalid JSON: " + message};
    return false;
  }
  bool at_end() const { return i_ >= s_.size(); }
  char peek() const { return s_[i_]; }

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
      return number(out.number);
    }
    for (const auto& [word, type, b] : {std::tuple{"true", JsonValue::Type::kBool, true},
                                        std::tuple{"false", JsonValue::Type::kBool, false},
                                        std::tuple{"null", JsonValue::Type::kNull, false}}) {
      const std::string_view w(word);
      if (s_.substr(i_, w.size()) == w) {
        i_ += w.size();
        out.type = type;
        out.boolean = b;
        return true;
      }
    }
    return fail(std::string("expected a value, got '") + c + "'");
  }

  bool object(JsonValue& out, int depth) {
    if (depth >= kMaxDepth) return fail("nested deeper than 32 levels");
    out.type = JsonValue::Type::kObject;
    ++i_;  // '{'
    skip_space();
    if (!at_end() && peek() == '}') {
      ++i_;
      return true;
    }
    while (true) {
      skip_space();
      JsonMember m;
      m.line = line_;
      m.column = column();
      if (at_end() || peek() != '"') return fail("expected a string key");
      if (!string(m.key)) return false;
      for (const JsonMember& other : out.members) {
        if (other.key == m.key) {
          error_ = Error{file_, m.line, m.column,
                         "duplicate key \"" + m.key + "\" (first at line " + std::to_string(other.line) + ")"};
          return false;
        }
      }
      skip_space();
      if (at_end() || peek() != ':') return fail("expected ':' after the key");
      ++i_;
      skip_space();
      if (!value(m.value, depth + 1)) return false;
      out.members.push_back(std::move(m));
      skip_space();
      if (at_end()) return fail("expected ',' or '}', got the end of the file");
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() == '}') {
        ++i_;
        return true;
      }
      return fail(std::string("expected ',' or '}', got '") + peek() + "'");
    }
  }

  bool array(JsonValue& out, int depth) {
    if (depth >= kMaxDepth) return fail("nested deeper than 32 levels");
    out.type = JsonValue::Type::kArray;
    ++i_;  // '['
    skip_space();
    if (!at_end() && peek() == ']') {
      ++i_;
      return true;
    }
    while (true) {
      skip_space();
      JsonValue item;
      if (!value(item, depth + 1)) return false;
      out.items.push_back(std::move(item));
      skip_space();
      if (at_end()) return fail("expected ',' or ']', got the end of the file");
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() == ']') {
        ++i_;
        return true;
      }
      return fail(std::string("expected ',' or ']', got '") + peek() + "'");
    }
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
      if (c != '\\') {
        out += c;
        ++i_;
        continue;
      }
      ++i_;
      if (at_end()) return fail("unterminated string");
      const char e = peek();
      ++i_;
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          uint32_t cp = 0;
          if (!hex4(cp)) return false;
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            uint32_t low = 0;
            if (s_.substr(i_, 2) != "\\u") return fail("a high surrogate must be followed by \\u and a low one");
            i_ += 2;
            if (!hex4(low)) return false;
            if (low < 0xDC00 || low > 0xDFFF) return fail("a high surrogate must be followed by a low one");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            return fail("a low surrogate without a high one");
          }
          append_utf8(out, cp);
          break;
        }
        default:
          --i_;
          return fail(std::string("unknown escape '\\") + e + "'");
      }
    }
  }

  bool number(double& out) {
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
    const auto [end, ec] = std::from_chars(first, last, out);
    if (ec != std::errc() || end != last || !std::isfinite(out)) {
      i_ = start;
      return fail("number out of range");
    }
    return true;
  }

  std::string_view s_;
  std::string file_;
  size_t i_ = 0;
  int line_ = 1;
  size_t line_start_ = 0;
  Error error_;
};

// ---- the settings --------------------------------------------------------------------------

enum class Kind { kListen, kPath, kPaths, kNumber, kInteger, kBool, kLogLevel };

struct Setting {
  const char* key;   // in the config file
  const char* flag;  // on the command line, without "--"
  Kind kind;
  double min = 0.0, max = 0.0;  // kNumber, kInteger
  std::string GuffdConfig::*text = nullptr;
  double GuffdConfig::*number = nullptr;
  int GuffdConfig::*integer = nullptr;
  bool GuffdConfig::*boolean = nullptr;
  std::vector<std::string> GuffdConfig::*list = nullptr;  // kPaths
};

const std::vector<Setting>& settings() {
  static const std::vector<Setting> table = {
      {.key = "listen", .flag = "listen", .kind = Kind::kListen, .text = &GuffdConfig::listen},
      {.key = "tick_rate", .flag = "tick-rate", .kind = Kind::kNumber, .min = 1, .max = 1000,
       .number = &GuffdConfig::tick_rate},
      {.key = "max_fps", .flag = "max-fps", .kind = Kind::kNumber, .min = 1, .max = 1000,
       .number = &GuffdConfig::max_fps},
      {.key = "max_streams", .flag = "max-streams", .kind = Kind::kInteger, .min = 1, .max = 100000,
       .integer = &GuffdConfig::max_streams},
      {.key = "threads", .flag = "threads", .kind = Kind::kInteger, .min = 1, .max = 64,
       .integer = &GuffdConfig::threads},
      {.key = "log_level", .flag = "log-level", .kind = Kind::kLogLevel, .text = &GuffdConfig::log_level},
      {.key = "demo", .flag = "demo", .kind = Kind::kBool, .boolean = &GuffdConfig::demo},
      {.key = "demo_soldiers", .flag = "demo-soldiers", .kind = Kind::kInteger, .min = 0, .max = 10000,
       .integer = &GuffdConfig::demo_soldiers},
      {.key = "token_file", .flag = "token-file", .kind = Kind::kPath, .text = &GuffdConfig::token_file},
      {.key = "tls_cert", .flag = "tls-cert", .kind = Kind::kPath, .text = &GuffdConfig::tls_cert},
      {.key = "tls_key", .flag = "tls-key", .kind = Kind::kPath, .text = &GuffdConfig::tls_key},
      {.key = "snapshot_in", .flag = "snapshot-in", .kind = Kind::kPath, .text = &GuffdConfig::snapshot_in},
      {.key = "snapshot_out", .flag = "snapshot-out", .kind = Kind::kPath, .text = &GuffdConfig::snapshot_out},
      {.key = "types", .flag = "types", .kind = Kind::kPaths, .list = &GuffdConfig::types},
  };
  return table;
}

std::string format_number(double d) {
  char buf[64];
  // Whole numbers in full ("100000", not "1e+05"); others in the shortest form that reads back.
  const bool whole = d == std::floor(d) && std::fabs(d) < 1e15;
  const auto r = whole ? std::to_chars(buf, buf + sizeof buf, d, std::chars_format::fixed)
                       : std::to_chars(buf, buf + sizeof buf, d);
  return std::string(buf, r.ptr);
}

std::string describe(const JsonValue& v) {
  switch (v.type) {
    case JsonValue::Type::kNull: return "null";
    case JsonValue::Type::kBool: return v.boolean ? "true" : "false";
    case JsonValue::Type::kNumber: return "the number " + format_number(v.number);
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

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// " (did you mean \"tick_rate\"?)" for a near miss (a dash for an underscore, a typo or two).
std::string suggestion(std::string_view key) {
  std::string normal(key);
  std::replace(normal.begin(), normal.end(), '-', '_');
  const Setting* best = nullptr;
  size_t best_distance = 3;
  for (const Setting& s : settings()) {
    const size_t d = edit_distance(normal, s.key);
    if (d < best_distance) {
      best = &s;
      best_distance = d;
    }
  }
  return best ? std::string(" (did you mean \"") + best->key + "\"?)" : std::string();
}

bool valid_listen(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size() || s.size() - colon - 1 > 5) return false;
  int port = 0;
  for (size_t k = colon + 1; k < s.size(); ++k) {
    if (s[k] < '0' || s[k] > '9') return false;
    port = port * 10 + (s[k] - '0');
  }
  return port <= 65535;
}

std::string resolve_path(const std::string& path, const std::string& base_dir) {
  if (path.empty()) return path;
  fs::path p(path);
  if (p.is_relative()) p = fs::path(base_dir) / p;
  return p.lexically_normal().string();
}

// Stores `v` into the setting; "" on success, else what is wrong (without the location).
std::string assign(const Setting& s, const JsonValue& v, const std::string& base_dir, GuffdConfig& config) {
  using T = JsonValue::Type;
  switch (s.kind) {
    case Kind::kListen:
      if (v.type != T::kString) return "expected a string HOST:PORT, got " + describe(v);
      if (!valid_listen(v.text)) return "expected HOST:PORT with a port in 0..65535, got " + describe(v);
      config.*s.text = v.text;
      return {};
    case Kind::kPath:
      if (v.type == T::kNull) {
        config.*s.text = "";
        return {};
      }
      if (v.type != T::kString) return "expected a path (a string) or null, got " + describe(v);
      if (v.text.find('\0') != std::string::npos) return "a path cannot hold a NUL character";
      config.*s.text = resolve_path(v.text, base_dir);
      return {};
    case Kind::kPaths: {
      if (v.type != T::kArray) return "expected an array of paths (strings), got " + describe(v);
      if (v.items.size() > 64) return "at most 64 character types";
      std::vector<std::string> paths;
      for (const JsonValue& item : v.items) {
        if (item.type != T::kString || item.text.empty()) return "expected a path (a non-empty string), got " + describe(item);
        if (item.text.find('\0') != std::string::npos) return "a path cannot hold a NUL character";
        paths.push_back(resolve_path(item.text, base_dir));
      }
      config.*s.list = std::move(paths);
      return {};
    }
    case Kind::kLogLevel:
      for (const char* level : {"trace", "debug", "info", "warn", "error", "off"})
        if (v.type == T::kString && v.text == level) {
          config.*s.text = v.text;
          return {};
        }
      return "expected one of trace, debug, info, warn, error, off, got " + describe(v);
    case Kind::kBool:
      if (v.type != T::kBool) return "expected true or false, got " + describe(v);
      config.*s.boolean = v.boolean;
      return {};
    case Kind::kNumber:
    case Kind::kInteger: {
      const bool integer = s.kind == Kind::kInteger;
      if (v.type != T::kNumber) return std::string(integer ? "expected an integer" : "expected a number") + ", got " + describe(v);
      if (integer && v.number != std::floor(v.number)) return "expected an integer, got " + format_number(v.number);
      if (v.number < s.min || v.number > s.max)
        return "must be in [" + format_number(s.min) + ", " + format_number(s.max) + "], got " + format_number(v.number);
      if (integer) config.*s.integer = static_cast<int>(v.number);
      else config.*s.number = v.number;
      return {};
    }
  }
  return "unhandled setting";
}

}  // namespace

Result<GuffdConfig> parse_guffd_config(std::string_view text, const std::string& file, const std::string& base_dir,
                                       GuffdConfig config) {
  auto doc = JsonReader(text, file).document();
  if (!doc.ok()) return doc.error();
  const JsonValue& root = *doc;
  if (root.type != JsonValue::Type::kObject)
    return Error{file, root.line, root.column, "a guffd config is one JSON object, got " + describe(root)};
  for (const JsonMember& m : root.members) {
    const JsonValue& v = m.value;
    if (m.key == "format") {
      if (v.type != JsonValue::Type::kString || v.text != kGuffdConfigFormat)
        return Error{file, v.line, v.column,
                     std::string("format: expected \"") + kGuffdConfigFormat + "\", got " + describe(v)};
      continue;
    }
    const auto& table = settings();
    const auto it = std::find_if(table.begin(), table.end(), [&](const Setting& s) { return m.key == s.key; });
    if (it == table.end()) {
      std::string quoted;
      append_json_string(quoted, m.key);
      return Error{file, m.line, m.column, "unknown key " + quoted + suggestion(m.key)};
    }
    const std::string problem = assign(*it, v, base_dir, config);
    if (!problem.empty()) return Error{file, v.line, v.column, m.key + ": " + problem};
  }
  return config;
}

Result<GuffdConfig> load_guffd_config(const std::string& path, GuffdConfig config) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return Error{path, 0, 0, "cannot read the config file (no such file)"};
  if (fs::file_size(path, ec) > (1u << 20)) return Error{path, 0, 0, "the config file is larger than 1 MiB"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path, 0, 0, "cannot read the config file"};
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Error{path, 0, 0, "cannot read the config file"};
  const std::string dir = fs::absolute(fs::path(path), ec).parent_path().string();
  return parse_guffd_config(text, path, dir, std::move(config));
}

Result<bool> check_guffd_config(const GuffdConfig& config, const std::string& source) {
  if (config.tls_cert.empty() != config.tls_key.empty())
    return Error{source, 0, 0,
                 std::string("tls_cert and tls_key (--tls-cert, --tls-key) go together: ") +
                     (config.tls_cert.empty() ? "tls_key" : "tls_cert") + " is set, the other is not"};
  return true;
}

std::string guffd_config_json(const GuffdConfig& config) {
  std::string out = "{\n  \"format\": ";
  append_json_string(out, kGuffdConfigFormat);
  for (const Setting& s : settings()) {
    out += ",\n  ";
    append_json_string(out, s.key);
    out += ": ";
    switch (s.kind) {
      case Kind::kListen:
      case Kind::kLogLevel: append_json_string(out, config.*s.text); break;
      case Kind::kPath:
        if ((config.*s.text).empty()) out += "null";
        else append_json_string(out, config.*s.text);
        break;
      case Kind::kPaths: {
        out += "[";
        for (size_t i = 0; i < (config.*s.list).size(); ++i) {
          if (i) out += ", ";
          append_json_string(out, (config.*s.list)[i]);
        }
        out += "]";
        break;
      }
      case Kind::kBool: out += config.*s.boolean ? "true" : "false"; break;
      case Kind::kNumber: out += format_number(config.*s.number); break;
      case Kind::kInteger: out += std::to_string(config.*s.integer); break;
    }
  }
  out += "\n}\n";
  return out;
}

Result<std::vector<std::string>> read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path, 0, 0, "cannot read the token file"};
  std::vector<std::string> tokens;
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    if (!line.empty() && line[0] != '#') tokens.push_back(line);
  }
  if (tokens.empty()) return Error{path, 0, 0, "the token file holds no token"};
  return tokens;
}

ServerOptions to_server_options(const GuffdConfig& config, std::vector<std::string> tokens) {
  ServerOptions o;
  o.listen = config.listen;
  o.tick_rate = config.tick_rate;
  o.max_fps = config.max_fps;
  o.max_streams = config.max_streams;
  o.world_threads = config.threads;
  o.log_level = config.log_level;
  o.demo = config.demo;
  o.demo_soldiers = config.demo_soldiers;
  o.tokens = std::move(tokens);
  o.tls_cert = config.tls_cert;
  o.tls_key = config.tls_key;
  o.snapshot_in = config.snapshot_in;
  o.snapshot_out = config.snapshot_out;
  o.type_files = config.types;
  return o;
}

}  // namespace guff::server
