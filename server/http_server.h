#pragma once
// guffd's HTTP server for browsers (guffd --http HOST:PORT; docs/viewer.md): the viewer's static
// files (GET/HEAD from the web root) and, at /guff, the WebSocket that carries guff.v1 messages
// (web_protocol.h) to and from the service (web_stream.h). Boost.Beast on its own io_context and
// thread, so serving files or writing to slow sockets never delays the world's tick. TLS (https,
// wss) with the server's certificate when guffd has one.
//
// Lifecycle (GuffServer): start() after the gRPC server is up (it needs its in-process channel),
// stop() before the gRPC server shuts down: it closes every socket, cancels the calls the
// browsers started and waits for them (they are gRPC calls of the same server), then joins.

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "guff/base/result.h"
#include "log.h"

namespace guff::server {

inline constexpr int kMaxWebConnections = 1024;            // sockets at once (files and WebSockets); more are closed
inline constexpr size_t kMaxHttpRequestBytes = 16 * 1024;  // a request's header and body

struct HttpOptions {
  std::string host;               // to bind (as --listen's host)
  int port = 0;                   // 0: any free port
  bool fall_back_to_any = false;  // when `port` is taken, take any free one instead of failing
  std::string web_root;           // the viewer's files; empty or missing: "/" explains that
  std::string tls_cert, tls_key;  // PEM files; both set: TLS
};

// The viewer's files next to the binary: <dir of guffd>/../share/guff/web (the build tree and an
// installed tree are laid out alike); empty when there is no index.html there.
std::string default_web_root();

class HttpServer {
 public:
  // `channel` is the gRPC server's in-process channel; `log` outlives the server.
  HttpServer(HttpOptions options, std::shared_ptr<grpc::Channel> channel, Log& log);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving on its own thread; the bound port.
  Result<int> start();
  // Ends every connection and call, joins the thread. Idempotent.
  void stop();
  // "http://HOST:PORT/" (https with TLS), after start().
  std::string url() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace guff::server
