#pragma once
// What the online subcommands share: the connection flags (--server, --token, --timeout, --tls-ca,
// --tls-server-name) turned into a guff::client::Connection, the stream flags (--format, --ids),
// the gRPC error line, and the watch/replay JSON frame line. client/online.cpp, client/record.cpp.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "guff/client/connection.h"
#include "guff/client/subscription.h"
#include "guff/v1/guff.grpc.pb.h"

namespace guff::cli {

// The help group of the online commands.
inline constexpr const char* kOnline =
    "online commands (a running guffd; --server HOST:PORT, default 127.0.0.1:7777; --token T;\n"
    "  TLS: --tls-ca PEM [--tls-server-name NAME]; --timeout S for unary calls)";

// The connection flags' values (defaults: 127.0.0.1:7777, no token, 10 s, no TLS).
struct ServerFlags {
  std::string server = "127.0.0.1:7777";
  std::string token;
  double timeout = 10.0;        // seconds, the deadline of unary calls
  std::string tls_ca;           // PEM file of trust roots; turns TLS on
  std::string tls_server_name;  // the name checked against the certificate; turns TLS on (system roots)
};
// Adds the connection flags (help group "Connection") to an online command.
void add_server_flags(CLI::App& app, ServerFlags& flags);
// Opens the connection the flags describe. A --tls-ca file that cannot be read or holds no
// certificate is reported on stderr ("guff: --tls-ca 'FILE': ...") and gives nullopt.
std::optional<client::Connection> connect(const ServerFlags& flags);

// --format none|local|model|quantized|delta|state|vertices|vertices16 into `format`.
CLI::Option* add_format(CLI::App& app, guff::v1::PoseFormat& format, const std::string& help);
// --ids 1,2,3 into `ids` (checked as it is read: "bad --ids '1,x' (expected ids like 1,2,3)").
CLI::Option* add_ids(CLI::App& app, std::vector<uint32_t>& ids, const std::string& help);
const char* format_name(guff::v1::PoseFormat f);
// "1,2,3" into ids; false on a malformed list (an empty item, a non-number, more than 32 bits).
bool parse_id_list(const std::string& s, std::vector<uint32_t>& ids);

// Prints "guff WHAT: error (CODE): message" to stderr; returns 1.
int fail_status(const char* what, const grpc::Status& s);
int64_t unix_ns_now();
// One line of `guff watch --json` and `guff replay --json` for a frame, newline-terminated:
// {"tick", "server_time", "latency_ms", "drops", "bytes", "characters": [{"id", "state", "sequence",
// "frame", "clock", "position", "pose_bytes"}]}. Names come from `types`; an index out of range
// prints as "?".
std::string frame_json_line(const guff::v1::Frame& f, const guff::v1::ListTypesReply& types, double latency_ms);
// The p-quantile (0..1) of v by nth_element (reorders v); 0 when empty.
double percentile(std::vector<double>& v, double p);

// A stream at `fps` in `format` of `ids` (every character when empty), without reconnecting:
// what watch and load subscribe with.
client::SubscribeOptions stream_options(double fps, guff::v1::PoseFormat format, const std::vector<uint32_t>& ids);

}  // namespace guff::cli
