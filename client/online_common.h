#pragma once
// What every online subcommand shares: the connection (server, token, stub), common flags, and
// small parsers. client/online.cpp, client/record.cpp and the others use it.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "args.h"
#include "guff/v1/guff.grpc.pb.h"

namespace guff::cli {

struct Connection {
  std::string server = "127.0.0.1:7777";
  std::string token;
  double timeout = 10.0;  // seconds, the deadline of unary calls (--timeout)
  // TLS (on with --tls-ca or --tls-server-name): the trust roots' PEM text (empty: the system's)
  // and the name checked against the server's certificate (empty: the host of --server).
  bool tls = false;
  std::string tls_roots_pem;
  std::string tls_server_name;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<guff::v1::Guff::Stub> stub;

  // A context with a deadline `seconds` from now and the bearer token when one was given.
  std::unique_ptr<grpc::ClientContext> context(double seconds) const;
  // A fresh channel to the same server with the same credentials (load opens one per client).
  std::shared_ptr<grpc::Channel> new_channel() const;
};

// The flags every online command takes (--server, --token, --timeout, --tls-ca, --tls-server-name)
// added to `flags`.
std::set<std::string> with_common(std::set<std::string> flags);
// The connection the common flags describe. --tls-ca PEM (trust roots) turns TLS on; so does
// --tls-server-name NAME alone (with the system's roots). A --tls-ca file that cannot be read or
// holds no certificate is reported on stderr and the process exits 1.
Connection connect(const Args& args);

// Prints "guff WHAT: error (CODE): message" to stderr; returns 1.
int fail_status(const char* what, const grpc::Status& s);
// Reads --flag as a number into `out` when present; false (after a message) when malformed.
bool number(const Args& args, const std::string& flag, double& out);
bool parse_u32(const std::string& s, uint32_t& out);
// "1,2,3" into report's interest id list; false on a malformed id.
bool parse_id_list(const std::string& s, guff::v1::ClientReport& report);
// none|local|model|quantized|vertices|vertices16
bool parse_format(const std::string& s, guff::v1::PoseFormat& f);
int64_t unix_ns_now();
// One line of `guff watch --json` and `guff replay --json` for a frame, newline-terminated:
// {"tick", "server_time", "latency_ms", "drops", "bytes", "characters": [{"id", "state", "sequence",
// "frame", "clock", "position", "pose_bytes"}]}. Names come from `types`; an index out of range
// prints as "?".
std::string frame_json_line(const guff::v1::Frame& f, const guff::v1::ListTypesReply& types, double latency_ms);
// The p-quantile (0..1) of v by nth_element (reorders v); 0 when empty.
double percentile(std::vector<double>& v, double p);

}  // namespace guff::cli
