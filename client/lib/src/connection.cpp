#include "guff/client/connection.h"

#include <cmath>
#include <fstream>
#include <iterator>

namespace guff::client {

std::string status_text(const grpc::Status& status) {
  static constexpr const char* kNames[] = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const int code = static_cast<int>(status.error_code());
  const std::string name = code >= 0 && code < static_cast<int>(std::size(kNames)) ? kNames[code] : "status";
  return name + " (" + std::to_string(code) + "): " + status.error_message();
}

Result<std::string> read_tls_roots(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) return Error{path, 0, 0, "cannot read the file"};
  std::string pem((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (pem.find("-----BEGIN CERTIFICATE-----") == std::string::npos)
    return Error{path, 0, 0, "holds no PEM certificate"};
  return pem;
}

Result<Connection> Connection::open(ConnectOptions options) {
  if (!(options.timeout > 0.0 && options.timeout <= 3600.0))
    return Error{"", 0, 0, "timeout must be in (0, 3600] seconds, got " + std::to_string(options.timeout)};
  if (options.address.empty()) return Error{"", 0, 0, "no server address"};
  if (!options.tls_roots_pem.empty() || !options.tls_server_name.empty()) options.tls = true;
  Connection c;
  c.options_ = std::move(options);
  c.channel_ = c.new_channel();
  c.stub_ = guff::v1::Guff::NewStub(c.channel_);
  return c;
}

std::unique_ptr<grpc::ClientContext> Connection::context(double seconds) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  const double s = seconds > 0.0 ? seconds : options_.timeout;
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(s)));
  authorize(*ctx);
  return ctx;
}

void Connection::authorize(grpc::ClientContext& context) const {
  if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
}

std::shared_ptr<grpc::Channel> Connection::new_channel() const {
  grpc::ChannelArguments ch;
  ch.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
  ch.SetMaxReceiveMessageSize(options_.max_receive_bytes);
  if (!options_.tls) return grpc::CreateCustomChannel(options_.address, grpc::InsecureChannelCredentials(), ch);
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = options_.tls_roots_pem;
  if (!options_.tls_server_name.empty()) ch.SetSslTargetNameOverride(options_.tls_server_name);
  return grpc::CreateCustomChannel(options_.address, grpc::SslCredentials(ssl), ch);
}

}  // namespace guff::client
