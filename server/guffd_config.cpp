// server/guffd_config.h.
#include "guffd_config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "guff/base/json.h"
#include "guff/base/json_reader.h"
#include "guff/base/suggest.h"
#include "server_limits.h"

namespace guff::server {
namespace {

namespace fs = std::filesystem;

// ---- the settings --------------------------------------------------------------------------

enum class Kind { kListen, kHttp, kPath, kPaths, kNumber, kInteger, kBool, kLogLevel };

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

// One row of the table per kind: the key in the file, the flag, where the value goes.
Setting text_setting(const char* key, const char* flag, Kind kind, std::string GuffdConfig::*text) {
  return {.key = key, .flag = flag, .kind = kind, .text = text};
}
Setting number_setting(const char* key, const char* flag, limits::Range range, double GuffdConfig::*number) {
  return {.key = key, .flag = flag, .kind = Kind::kNumber, .min = range.min, .max = range.max, .number = number};
}
Setting integer_setting(const char* key, const char* flag, limits::Range range, int GuffdConfig::*integer) {
  return {.key = key, .flag = flag, .kind = Kind::kInteger, .min = range.min, .max = range.max, .integer = integer};
}
Setting bool_setting(const char* key, const char* flag, bool GuffdConfig::*boolean) {
  return {.key = key, .flag = flag, .kind = Kind::kBool, .boolean = boolean};
}
Setting paths_setting(const char* key, const char* flag, std::vector<std::string> GuffdConfig::*list) {
  return {.key = key, .flag = flag, .kind = Kind::kPaths, .list = list};
}

const std::vector<Setting>& settings() {
  using C = GuffdConfig;
  static const std::vector<Setting> table = {
      text_setting("listen", "listen", Kind::kListen, &C::listen),
      number_setting("tick_rate", "tick-rate", limits::kTickRate, &C::tick_rate),
      number_setting("max_fps", "max-fps", limits::kMaxFps, &C::max_fps),
      integer_setting("max_streams", "max-streams", limits::kMaxStreams, &C::max_streams),
      integer_setting("max_characters", "max-characters", limits::kMaxCharacters, &C::max_characters),
      number_setting("tick_budget_share", "tick-budget-share", limits::kTickBudgetShare, &C::tick_budget_share),
      integer_setting("threads", "threads", limits::kThreads, &C::threads),
      text_setting("log_level", "log-level", Kind::kLogLevel, &C::log_level),
      bool_setting("demo", "demo", &C::demo),
      integer_setting("demo_soldiers", "demo-soldiers", limits::kDemoSoldiers, &C::demo_soldiers),
      text_setting("token_file", "token-file", Kind::kPath, &C::token_file),
      text_setting("tls_cert", "tls-cert", Kind::kPath, &C::tls_cert),
      text_setting("tls_key", "tls-key", Kind::kPath, &C::tls_key),
      text_setting("snapshot_in", "snapshot-in", Kind::kPath, &C::snapshot_in),
      text_setting("snapshot_out", "snapshot-out", Kind::kPath, &C::snapshot_out),
      number_setting("snapshot_every", "snapshot-every", limits::kSnapshotEvery, &C::snapshot_every),
      number_setting("snapshot_download_seconds", "snapshot-download-seconds", limits::kSnapshotDownloadSeconds,
                     &C::snapshot_download_seconds),
      paths_setting("types", "types", &C::types),
      text_setting("http", "http", Kind::kHttp, &C::http),
  };
  return table;
}

// " (did you mean \"tick_rate\"?)" for a near miss (a dash for an underscore, a typo or two).
std::string suggestion(std::string_view key) {
  std::vector<std::string_view> keys;
  for (const Setting& s : settings()) keys.emplace_back(s.key);
  return did_you_mean(key, keys);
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
      if (v.type != T::kString) return "expected a string HOST:PORT, got " + describe_json(v);
      if (!valid_listen(v.text)) return "expected HOST:PORT with a port in 0..65535, got " + describe_json(v);
      config.*s.text = v.text;
      return {};
    case Kind::kHttp:
      if (v.type == T::kNull || (v.type == T::kString && (v.text.empty() || v.text == "off"))) {
        config.*s.text = v.type == T::kNull ? "" : v.text;
        return {};
      }
      if (v.type != T::kString || !valid_listen(v.text))
        return "expected HOST:PORT with a port in 0..65535, \"off\" or null, got " + describe_json(v);
      config.*s.text = v.text;
      return {};
    case Kind::kPath:
      if (v.type == T::kNull) {
        config.*s.text = "";
        return {};
      }
      if (v.type != T::kString) return "expected a path (a string) or null, got " + describe_json(v);
      if (v.text.find('\0') != std::string::npos) return "a path cannot hold a NUL character";
      config.*s.text = resolve_path(v.text, base_dir);
      return {};
    case Kind::kPaths: {
      if (v.type != T::kArray) return "expected an array of paths (strings), got " + describe_json(v);
      if (v.items.size() > 64) return "at most 64 character types";
      std::vector<std::string> paths;
      for (const JsonValue& item : v.items) {
        if (item.type != T::kString || item.text.empty())
          return "expected a path (a non-empty string), got " + describe_json(item);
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
      return "expected one of trace, debug, info, warn, error, off, got " + describe_json(v);
    case Kind::kBool:
      if (v.type != T::kBool) return "expected true or false, got " + describe_json(v);
      config.*s.boolean = v.boolean;
      return {};
    case Kind::kNumber:
    case Kind::kInteger: {
      const bool integer = s.kind == Kind::kInteger;
      if (v.type != T::kNumber)
        return std::string(integer ? "expected an integer" : "expected a number") + ", got " + describe_json(v);
      if (integer && v.number != std::floor(v.number))
        return "expected an integer, got " + format_json_number(v.number);
      if (v.number < s.min || v.number > s.max)
        return "must be in [" + format_json_number(s.min) + ", " + format_json_number(s.max) + "], got " +
               format_json_number(v.number);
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
  auto doc = read_json(text, file);
  if (!doc.ok()) return doc.error();
  const JsonValue& root = *doc;
  if (root.type != JsonValue::Type::kObject)
    return Error{file, root.line, root.column, "a guffd config is one JSON object, got " + describe_json(root)};
  for (const JsonMember& m : root.members) {
    const JsonValue& v = m.value;
    if (m.key == "format") {
      if (v.type != JsonValue::Type::kString || v.text != kGuffdConfigFormat)
        return Error{file, v.line, v.column,
                     std::string("format: expected \"") + kGuffdConfigFormat + "\", got " + describe_json(v)};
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
  if (config.snapshot_every > 0.0 && config.snapshot_out.empty())
    return Error{source, 0, 0, "snapshot_every (--snapshot-every) needs snapshot_out (--snapshot-out): where to write"};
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
      case Kind::kHttp:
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
      case Kind::kNumber: out += format_json_number(config.*s.number); break;
      case Kind::kInteger: out += std::to_string(config.*s.integer); break;
    }
  }
  out += "\n}\n";
  return out;
}

Result<std::vector<std::string>> read_token_file(const std::string& path, std::vector<std::string>* warnings) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path, 0, 0, "cannot read the token file"};
  std::vector<std::string> tokens;
  std::vector<int> lines;  // where each token is
  auto warn = [&](int line, const std::string& what) {
    if (warnings != nullptr) warnings->push_back(path + ":" + std::to_string(line) + ": " + what);
  };
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    size_t begin = 0, end = line.size();
    while (begin < end && blank(line[begin])) ++begin;
    while (end > begin && blank(line[end - 1])) --end;
    if (begin == end || line[begin] == '#') continue;  // empty, or a comment (indented or not)
    const std::string token = line.substr(begin, end - begin);
    // Never the token itself in a message: its line says which one.
    const auto same = std::find(tokens.begin(), tokens.end(), token);
    if (same != tokens.end()) {
      warn(number,
           "this token repeats the one on line " + std::to_string(lines[size_t(same - tokens.begin())]) + " (ignored)");
      continue;
    }
    if (token.size() < kMinTokenBytes)
      warn(number, "this token is " + std::to_string(token.size()) + " bytes; tokens under " +
                       std::to_string(kMinTokenBytes) + " bytes are easy to guess");
    tokens.push_back(token);
    lines.push_back(number);
  }
  if (in.bad()) return Error{path, 0, 0, "cannot read the token file"};
  if (tokens.empty()) return Error{path, 0, 0, "the token file holds no token"};
  return tokens;
}

ServerOptions to_server_options(const GuffdConfig& config, std::vector<std::string> tokens) {
  ServerOptions o;
  o.listen = config.listen;
  o.tick_rate = config.tick_rate;
  o.max_fps = config.max_fps;
  o.max_streams = config.max_streams;
  o.max_characters = config.max_characters;
  o.tick_budget_share = config.tick_budget_share;
  o.world_threads = config.threads;
  o.log_level = config.log_level;
  o.demo = config.demo;
  o.demo_soldiers = config.demo_soldiers;
  o.tokens = std::move(tokens);
  o.token_file = config.token_file;
  o.tls_cert = config.tls_cert;
  o.tls_key = config.tls_key;
  o.snapshot_in = config.snapshot_in;
  o.snapshot_out = config.snapshot_out;
  o.snapshot_every = config.snapshot_every;
  o.snapshot_download_seconds = config.snapshot_download_seconds;
  o.type_files = config.types;
  o.http = config.http;
  return o;
}

}  // namespace guff::server
