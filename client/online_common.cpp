// client/online_common.h.
#include "online_common.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "guff/base/json.h"

namespace guff::cli {

void add_server_flags(CLI::App& app, ServerFlags& f) {
  const std::string g = "Connection";
  add_text(app, "--server", f.server, "the guffd to talk to (default 127.0.0.1:7777)", "HOST:PORT")->group(g);
  add_text(app, "--token", f.token, "bearer token (guffd --token-file)", "TOKEN")->group(g);
  add_number(app, "timeout", f.timeout, {.lo = 0, .hi = 3600, .lo_open = true, .needs = "seconds in (0, 3600]"},
             "deadline of unary calls in seconds (default 10)", "S")
      ->group(g);
  add_text(app, "--tls-ca", f.tls_ca, "TLS with these trust roots", "PEM")->group(g);
  add_text(app, "--tls-server-name", f.tls_server_name, "TLS, checking this name in the certificate", "NAME")->group(g);
}

std::optional<client::Connection> connect(const ServerFlags& f) {
  client::ConnectOptions o;
  o.address = f.server;
  o.token = f.token;
  o.timeout = f.timeout;
  o.tls_server_name = f.tls_server_name;
  o.tls = !f.tls_server_name.empty();
  if (!f.tls_ca.empty()) {
    auto pem = client::read_tls_roots(f.tls_ca);
    if (!pem.ok()) {
      std::fprintf(stderr, "guff: --tls-ca '%s': %s\n", f.tls_ca.c_str(), pem.error().message.c_str());
      return std::nullopt;
    }
    o.tls_roots_pem = std::move(*pem);
    o.tls = true;
  }
  auto c = client::Connection::open(std::move(o));
  if (!c.ok()) {
    std::fprintf(stderr, "guff: %s\n", c.error().message.c_str());
    return std::nullopt;
  }
  return std::move(*c);
}

CLI::Option* add_format(CLI::App& app, guff::v1::PoseFormat& format, const std::string& help) {
  return app
      .add_option_function<std::string>(
          "--format",
          [&format](const std::string& s) {
            if (s == "none") format = guff::v1::POSE_NONE;
            else if (s == "local") format = guff::v1::POSE_LOCAL_F32;
            else if (s == "model") format = guff::v1::POSE_MODEL_F32;
            else if (s == "quantized") format = guff::v1::POSE_JOINTS_QUANTIZED;
            else if (s == "delta") format = guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
            else if (s == "state") format = guff::v1::POSE_STATE;
            else if (s == "vertices") format = guff::v1::POSE_VERTICES_F32;
            else if (s == "vertices16") format = guff::v1::POSE_VERTICES_Q16;
            else
              throw CLI::ValidationError(
                  "--format is none|local|model|quantized|delta|state|vertices|vertices16, got '" + s + "'");
          },
          help)
      ->type_name("F")
      ->take_last();
}

CLI::Option* add_ids(CLI::App& app, std::vector<uint32_t>& ids, const std::string& help) {
  return app
      .add_option_function<std::string>(
          "--ids",
          [&ids](const std::string& s) {
            std::vector<uint32_t> read;
            if (!parse_id_list(s, read)) throw CLI::ValidationError("bad --ids '" + s + "' (expected ids like 1,2,3)");
            ids = std::move(read);
          },
          help)
      ->type_name("1,2,...")
      ->take_last();
}

const char* format_name(guff::v1::PoseFormat f) {
  switch (f) {
    case guff::v1::POSE_NONE: return "none";
    case guff::v1::POSE_LOCAL_F32: return "local";
    case guff::v1::POSE_MODEL_F32: return "model";
    case guff::v1::POSE_JOINTS_QUANTIZED: return "quantized";
    case guff::v1::POSE_JOINTS_QUANTIZED_DELTA: return "delta";
    case guff::v1::POSE_STATE: return "state";
    case guff::v1::POSE_VERTICES_F32: return "vertices";
    case guff::v1::POSE_VERTICES_Q16: return "vertices16";
    default: return "unknown";
  }
}

bool parse_id_list(const std::string& s, std::vector<uint32_t>& ids) {
  size_t at = 0;
  while (at <= s.size()) {
    const size_t comma = std::min(s.find(',', at), s.size());
    const auto id = parse_number(s.substr(at, comma - at), true);
    if (!id || *id < 0 || *id > 4294967295.0) return false;
    ids.push_back(static_cast<uint32_t>(*id));
    at = comma + 1;
  }
  return true;
}

int fail_status(const char* what, const grpc::Status& s) {
  std::fprintf(stderr, "guff %s: %s (%d): %s\n", what,
               s.error_code() == grpc::StatusCode::UNAVAILABLE ? "unavailable" : "error",
               static_cast<int>(s.error_code()), s.error_message().c_str());
  return 1;
}

int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

namespace {
const std::string& name_at(const google::protobuf::RepeatedPtrField<std::string>& names, uint32_t i) {
  static const std::string unknown = "?";
  return i < static_cast<uint32_t>(names.size()) ? names[static_cast<int>(i)] : unknown;
}
}  // namespace

std::string frame_json_line(const guff::v1::Frame& f, const guff::v1::ListTypesReply& types, double latency_ms) {
  std::string line = "{\"tick\": " + std::to_string(f.tick()) +
                     ", \"server_time\": " + std::to_string(f.server_time()) +
                     ", \"latency_ms\": " + std::to_string(latency_ms) + ", \"drops\": " + std::to_string(f.drops()) +
                     ", \"bytes\": " + std::to_string(f.ByteSizeLong()) + ", \"characters\": [";
  static const guff::v1::CharacterTypeInfo no_type;
  for (int i = 0; i < f.characters_size(); ++i) {
    const auto& ch = f.characters(i);
    const auto& type = ch.type_index() < static_cast<uint32_t>(types.types_size())
                           ? types.types(static_cast<int>(ch.type_index()))
                           : no_type;
    line += i ? ", " : "";
    line += "{\"id\": " + std::to_string(ch.id()) + ", \"state\": ";
    append_json_string(line, name_at(type.states(), ch.state_index()));
    line += ", \"sequence\": ";
    append_json_string(line, name_at(type.sequences(), ch.sequence_index()));
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ", \"frame\": %.3f, \"clock\": %.3f, \"position\": [%.2f, %.2f, %.2f], \"pose_bytes\": %zu}",
                  ch.frame(), ch.clock(), static_cast<double>(ch.position().x()),
                  static_cast<double>(ch.position().y()), static_cast<double>(ch.position().z()), ch.pose().size());
    line += buf;
  }
  line += "]";
  if (f.max_kbps() > 0) {  // a budgeted stream: the budget, what it used, the characters left out
    line += ", \"max_kbps\": " + std::to_string(f.max_kbps()) +
            ", \"budget_kbps\": " + std::to_string(f.budget_kbps()) + ", \"deferred\": [";
    uint32_t id = 0;
    for (int i = 0; i < f.deferred_id_gaps_size(); ++i)
      line += (i ? ", " : "") + std::to_string(id += f.deferred_id_gaps(i));
    line += "]";
  }
  line += "}\n";
  return line;
}


client::SubscribeOptions stream_options(double fps, guff::v1::PoseFormat format, const std::vector<uint32_t>& ids) {
  client::SubscribeOptions so;
  so.fps = fps;
  so.format = format;
  if (!ids.empty()) so.interest = client::Interest::only(ids);
  so.reconnect = false;
  return so;
}

}  // namespace guff::cli
