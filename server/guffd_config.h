#pragma once
// guffd's settings: one table of every setting, read from a JSON config file (`guffd --config FILE`)
// and from command-line flags (which override the file), validated the same way from both, and
// printed back as JSON (`guffd --print-config`).
//
// The file is one JSON object whose keys are the settings below (all optional; "format", when
// present, must be "guff.guffd.config.v1"):
//
//   { "format": "guff.guffd.config.v1", "listen": "0.0.0.0:7777", "tick_rate": 60, "max_fps": 120,
//     "max_streams": 256, "max_characters": 20000, "tick_budget_share": 0.75, "threads": 1,
//     "log_level": "info", "demo": false, "demo_soldiers": 12,
//     "token_file": "tokens.txt", "tls_cert": null, "tls_key": null,
//     "snapshot_in": null, "snapshot_out": null, "snapshot_every": 0, "snapshot_download_seconds": 120,
//     "types": ["trooper/trooper.character.json"], "http": "127.0.0.1:7778" }
//
// "http" (flag: --http HOST:PORT) serves the browser viewer there (docs/viewer.md); "off" turns it off; null or
// "" is the default: on with "demo", at the gRPC port + 1.
// "types" (flag: --types A.json,B.json) lists character configurations (guff.config.v1 JSON, the
// format `guff tune plan` writes) loaded as character types besides the built-in soldier.
//
// The file is read by the strict reader of guff/base/json_reader.h (RFC 8259; invalid UTF-8,
// lone surrogates and duplicate keys are errors). Unknown keys, wrong types and out-of-range values
// are errors naming the file, line:column and key. Relative paths in a file resolve against the file's directory;
// relative paths in flags against the working directory; both are made absolute. An empty string or null path means
// "not set".

#include <string>
#include <string_view>
#include <vector>

#include "guff/base/result.h"
#include "guff_server.h"

namespace guff::server {

inline constexpr const char* kGuffdConfigFormat = "guff.guffd.config.v1";

struct GuffdConfig {
  std::string listen = ServerOptions{}.listen;
  double tick_rate = ServerOptions{}.tick_rate;
  double max_fps = ServerOptions{}.max_fps;
  int max_streams = ServerOptions{}.max_streams;
  int max_characters = ServerOptions{}.max_characters;
  double tick_budget_share = ServerOptions{}.tick_budget_share;
  int threads = ServerOptions{}.world_threads;
  std::string log_level = ServerOptions{}.log_level;  // trace|debug|info|warn|error|off
  bool demo = ServerOptions{}.demo;
  int demo_soldiers = ServerOptions{}.demo_soldiers;
  std::string token_file;  // one token per line; empty: no authentication
  std::string tls_cert, tls_key;
  std::string snapshot_in, snapshot_out;
  double snapshot_every = ServerOptions{}.snapshot_every;  // seconds; 0: only at shutdown
  double snapshot_download_seconds = ServerOptions{}.snapshot_download_seconds;
  std::vector<std::string> types;  // character configuration files
  std::string http;                // the viewer: "HOST:PORT", "off", or "" (default: on with demo, ServerOptions::http)

  bool operator==(const GuffdConfig&) const = default;
};

// Parses config text over `config` (settings the text leaves out keep their values). `file` names
// the text in errors; relative paths resolve against `base_dir`.
Result<GuffdConfig> parse_guffd_config(std::string_view text, const std::string& file, const std::string& base_dir,
                                       GuffdConfig config = {});
// Reads and parses FILE (relative paths against its directory).
Result<GuffdConfig> load_guffd_config(const std::string& path, GuffdConfig config = {});

// Checks across settings (tls_cert and tls_key go together; snapshot_every needs snapshot_out). `source` names where
// the settings came from in the message (the config file, or empty).
Result<bool> check_guffd_config(const GuffdConfig& config, const std::string& source);

// The configuration as a config file ("format" first, then every setting; unset paths as null).
std::string guffd_config_json(const GuffdConfig& config);

// Reads a token file: one token per line, blanks (space, tab, CR, FF, VT) trimmed on both sides,
// empty lines ignored, a line whose first non-blank character is '#' a comment. An error when it
// cannot be read or holds no token. `warnings` (when given) receives "FILE:LINE: ..." for a token
// repeated (kept once) and for one shorter than kMinTokenBytes; no message holds a token.
inline constexpr size_t kMinTokenBytes = 16;
Result<std::vector<std::string>> read_token_file(const std::string& path, std::vector<std::string>* warnings = nullptr);

// The server options of a configuration: its token file (ServerOptions::token_file, which the
// server reads at start and again on SIGHUP) and, for servers built in code, `tokens`.
ServerOptions to_server_options(const GuffdConfig& config, std::vector<std::string> tokens);

}  // namespace guff::server
