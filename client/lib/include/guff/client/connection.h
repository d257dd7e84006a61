#pragma once
// guff::client — the connection to a guffd: address, bearer token, TLS, deadlines, and the
// generated stub. The SDK's subscribe/decode/interpolate parts build on this (docs/design.md).

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "guff/base/result.h"
#include "guff/v1/guff.grpc.pb.h"

namespace guff::client {

struct ConnectOptions {
  std::string address = "127.0.0.1:7777";  // host:port
  std::string token;                       // sent as "authorization: Bearer <token>" when not empty
  double timeout = 10.0;                   // seconds: the deadline of unary calls, (0, 3600]
  // TLS is on when `tls` is set or either field below is: the trust roots' PEM text (empty: the
  // system's) and the name checked against the server's certificate (empty: the host of address).
  bool tls = false;
  std::string tls_roots_pem;
  std::string tls_server_name;
  int max_receive_bytes = 64 << 20;
};

// Reads a PEM file of trust roots; fails (naming the file) when it cannot be read or holds no
// certificate.
Result<std::string> read_tls_roots(const std::string& path);

// "RESOURCE_EXHAUSTED (8): the server's message", for errors the SDK returns.
std::string status_text(const grpc::Status& status);

class Connection {
 public:
  // Checks the options (fails on a bad timeout) and opens a channel; connecting is lazy, as
  // gRPC's is: the first call reports UNAVAILABLE when nobody listens.
  static Result<Connection> open(ConnectOptions options);

  const ConnectOptions& options() const { return options_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  guff::v1::Guff::Stub& stub() const { return *stub_; }

  // A context with a deadline `seconds` from now (<= 0: the options' timeout) and the token.
  std::unique_ptr<grpc::ClientContext> context(double seconds = 0.0) const;
  // Sets the token on a context the caller made (streams: no deadline).
  void authorize(grpc::ClientContext& context) const;
  // A fresh channel to the same server with the same credentials (a connection of its own).
  std::shared_ptr<grpc::Channel> new_channel() const;

 private:
  ConnectOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::shared_ptr<guff::v1::Guff::Stub> stub_;
};

}  // namespace guff::client
