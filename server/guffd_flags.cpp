// server/guffd_flags.h. A flag is applied as the one-key config text it stands for, read by the
// config file's own parser, so a flag and its key cannot drift apart in what they accept.
#include "guffd_flags.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

#include "guff/base/json.h"

namespace guff::server {

const std::vector<GuffdFlag>& guffd_flags() {
  using K = GuffdFlag::Kind;
  static const std::vector<GuffdFlag> flags = {
      {"listen", K::kText, "HOST:PORT", "where to serve (default 127.0.0.1:7777; port 0 picks a free port)"},
      {"tick-rate", K::kNumber, "HZ", "world ticks per second (default 60)"},
      {"max-fps", K::kNumber, "FPS", "the highest rate a stream is served at (default 120)"},
      {"max-streams", K::kNumber, "N", "concurrent streams (default 256)"},
      {"max-characters", K::kNumber, "N", "live characters; Spawn beyond is refused (default 20000)"},
      {"tick-budget-share", K::kNumber, "SHARE",
       "refuse Spawn when the world's measured cost would pass this share of the tick (default 0.75; 0: off)"},
      {"threads", K::kNumber, "N", "threads that tick the world and encode its frames (default 1)"},
      {"log-level", K::kText, "LEVEL", "trace|debug|info|warn|error|off (default info)"},
      {"demo", K::kSwitch, "", "a dozen sample soldiers and an enemy that wanders and shoots"},
      {"no-demo", K::kSwitch, "", "no demo (overrides a file's, or an earlier --demo)"},
      {"demo-soldiers", K::kNumber, "N", "how many demo soldiers (default 12)"},
      {"token-file", K::kText, "FILE", "one token per line; clients send 'authorization: Bearer TOKEN'"},
      {"tls-cert", K::kText, "PEM", "serve TLS with this certificate chain (with --tls-key)"},
      {"tls-key", K::kText, "PEM", "the certificate's private key"},
      {"snapshot-in", K::kText, "FILE", "load a world snapshot at start"},
      {"snapshot-out", K::kText, "FILE", "write a world snapshot at shutdown (replaced atomically)"},
      {"snapshot-every", K::kNumber, "SECONDS",
       "also write --snapshot-out every SECONDS while serving, off the tick thread (default 0: only at shutdown)"},
      {"snapshot-download-seconds", K::kNumber, "SECONDS",
       "cancel a client's binary snapshot (GetSnapshot with include_binary, DownloadSnapshot) still running after "
       "SECONDS (default 120)"},
      {"types", K::kList, "A.json,...",
       "character configurations (as `guff tune plan` writes them) to serve besides the built-in soldier"},
      {"http", K::kText, "HOST:PORT",
       "serve the browser viewer there (port 0 picks one; 'off': not even with --demo, which serves it at the "
       "gRPC port + 1)"},
  };
  return flags;
}

std::vector<std::string> guffd_value_flags() {
  std::vector<std::string> r;
  for (const GuffdFlag& f : guffd_flags())
    if (f.kind != GuffdFlag::Kind::kSwitch) r.push_back(f.name);
  return r;
}

std::vector<std::string> guffd_bool_flags() {
  std::vector<std::string> r;
  for (const GuffdFlag& f : guffd_flags())
    if (f.kind == GuffdFlag::Kind::kSwitch) r.push_back(f.name);
  return r;
}

Result<bool> apply_guffd_flag(GuffdConfig& config, const std::string& flag, const std::string& value) {
  const auto& flags = guffd_flags();
  const auto it = std::find_if(flags.begin(), flags.end(), [&](const GuffdFlag& f) { return f.name == flag; });
  if (it == flags.end()) return Error{"", 0, 0, "unknown option --" + flag};
  const bool negated = it->kind == GuffdFlag::Kind::kSwitch && flag.rfind("no-", 0) == 0;
  std::string key = negated ? flag.substr(3) : flag;
  std::replace(key.begin(), key.end(), '-', '_');
  std::string text = "{";
  append_json_string(text, key);
  text += ": ";
  switch (it->kind) {
    case GuffdFlag::Kind::kSwitch: text += negated ? "false" : "true"; break;
    case GuffdFlag::Kind::kText: append_json_string(text, value); break;
    case GuffdFlag::Kind::kList: {  // comma-separated on the command line
      text += "[";
      for (size_t at = 0; at <= value.size() && !value.empty();) {
        const size_t comma = std::min(value.find(',', at), value.size());
        if (at > 0) text += ", ";
        append_json_string(text, value.substr(at, comma - at));
        at = comma + 1;
      }
      text += "]";
      break;
    }
    case GuffdFlag::Kind::kNumber: {
      // Strict: the whole text is one finite number; written back in the shortest form that
      // reads as the same double (valid JSON).
      double v = 0.0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
      if (value.empty() || ec != std::errc() || end != value.data() + value.size() || !std::isfinite(v))
        return Error{"", 0, 0, "--" + flag + " needs a number, got '" + value + "'"};
      char buf[64];
      const auto r = std::to_chars(buf, buf + sizeof buf, v);
      text.append(buf, r.ptr);
      break;
    }
  }
  text += "}";
  std::error_code ec;
  auto applied = parse_guffd_config(text, "--" + flag, std::filesystem::current_path(ec).string(), config);
  if (!applied.ok()) {
    // "tick_rate: must be in [1, 1000], got 0" -> "--tick-rate: must be in [1, 1000], got 0".
    std::string message = applied.error().message;
    if (message.rfind(key + ": ", 0) == 0) message = message.substr(key.size() + 2);
    return Error{"", 0, 0, "--" + flag + ": " + message};
  }
  config = std::move(*applied);
  return true;
}

Result<bool> apply_guffd_flags(GuffdConfig& config, const std::vector<std::pair<std::string, std::string>>& flags) {
  for (const auto& [flag, value] : flags)
    if (auto applied = apply_guffd_flag(config, flag, value); !applied.ok()) return applied.error();
  return true;
}

}  // namespace guff::server
