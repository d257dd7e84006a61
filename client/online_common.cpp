// client/online_common.h.
#include "online_common.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "guff/base/json.h"

namespace guff::cli {

std::unique_ptr<grpc::ClientContext> Connection::context(double seconds) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(seconds)));
  if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
  return ctx;
}

std::shared_ptr<grpc::Channel> Connection::new_channel() const {
  grpc::ChannelArguments ch;
  ch.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
  ch.SetMaxReceiveMessageSize(64 << 20);
  if (!tls) return grpc::CreateCustomChannel(server, grpc::InsecureChannelCredentials(), ch);
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = tls_roots_pem;
  if (!tls_server_name.empty()) ch.SetSslTargetNameOverride(tls_server_name);
  return grpc::CreateCustomChannel(server, grpc::SslCredentials(ssl), ch);
}

const std::set<std::string> kCommonValues = {"server", "token", "timeout", "tls-ca", "tls-server-name"};

std::set<std::string> with_common(std::set<std::string> flags) {
  flags.insert(kCommonValues.begin(), kCommonValues.end());
  return flags;
}

Connection connect(const Args& args) {
  Connection c;
  c.server = args.get("server").value_or(c.server);
  c.token = args.get("token").value_or("");
  if (auto t = args.get("timeout")) {
    char* end = nullptr;
    const double v = std::strtod(t->c_str(), &end);
    if (t->empty() || end != t->c_str() + t->size() || !(v > 0.0 && v <= 3600.0)) {
      std::fprintf(stderr, "guff: --timeout needs seconds in (0, 3600], got '%s'\n", t->c_str());
      std::exit(1);
    }
    c.timeout = v;
  }
  c.tls_server_name = args.get("tls-server-name").value_or("");
  c.tls = !c.tls_server_name.empty();
  if (auto ca = args.get("tls-ca")) {
    std::ifstream in(*ca, std::ios::binary);
    c.tls_roots_pem.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) c.tls_roots_pem.clear();
    if (c.tls_roots_pem.find("-----BEGIN CERTIFICATE-----") == std::string::npos) {
      std::fprintf(stderr, "guff: --tls-ca '%s': %s\n", ca->c_str(),
                   in.is_open() ? "holds no PEM certificate" : "cannot read the file");
      std::exit(1);
    }
    c.tls = true;
  }
  c.channel = c.new_channel();
  c.stub = guff::v1::Guff::NewStub(c.channel);
  return c;
}

int fail_status(const char* what, const grpc::Status& s) {
  std::fprintf(stderr, "guff %s: %s (%d): %s\n", what, s.error_code() == grpc::StatusCode::UNAVAILABLE ? "unavailable" : "error",
               static_cast<int>(s.error_code()), s.error_message().c_str());
  return 1;
}

bool number(const Args& args, const std::string& flag, double& out) {
  const auto v = args.get(flag);
  if (!v) return true;
  try {
    size_t used = 0;
    out = std::stod(*v, &used);
    if (used == v->size()) return true;
  } catch (...) {
  }
  std::fprintf(stderr, "guff: --%s needs a number, got '%s'\n", flag.c_str(), v->c_str());
  return false;
}

bool parse_u32(const std::string& s, uint32_t& out) {
  try {
    size_t used = 0;
    const unsigned long v = std::stoul(s, &used);
    if (used != s.size() || v > 0xffffffffUL) return false;
    out = static_cast<uint32_t>(v);
    return true;
  } catch (...) {
    return false;
  }
}

bool parse_id_list(const std::string& s, guff::v1::ClientReport& report) {
  size_t at = 0;
  while (at <= s.size()) {
    const size_t comma = std::min(s.find(',', at), s.size());
    uint32_t id = 0;
    if (!parse_u32(s.substr(at, comma - at), id)) return false;
    report.mutable_interest()->mutable_ids()->add_ids(id);
    at = comma + 1;
  }
  return true;
}

bool parse_format(const std::string& s, guff::v1::PoseFormat& f) {
  if (s == "none") f = guff::v1::POSE_NONE;
  else if (s == "local") f = guff::v1::POSE_LOCAL_F32;
  else if (s == "model") f = guff::v1::POSE_MODEL_F32;
  else if (s == "quantized") f = guff::v1::POSE_JOINTS_QUANTIZED;
  else if (s == "vertices") f = guff::v1::POSE_VERTICES_F32;
  else if (s == "vertices16") f = guff::v1::POSE_VERTICES_Q16;
  else return false;
  return true;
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
  std::string line = "{\"tick\": " + std::to_string(f.tick()) + ", \"server_time\": " + std::to_string(f.server_time()) +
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
    std::snprintf(buf, sizeof buf, ", \"frame\": %.3f, \"clock\": %.3f, \"position\": [%.2f, %.2f, %.2f], \"pose_bytes\": %zu}",
                  ch.frame(), ch.clock(), static_cast<double>(ch.position().x()), static_cast<double>(ch.position().y()),
                  static_cast<double>(ch.position().z()), ch.pose().size());
    line += buf;
  }
  line += "]}\n";
  return line;
}

}  // namespace guff::cli
