#pragma once
// GuffServer: the guffd service. One boost::asio::io_context thread owns the World, the tick
// timer and the signals; gRPC callback reactions (on gRPC's own threads, service.h) never touch
// the World: they validate, then post work to the io_context and finish from there. After each
// tick the io thread has the Publisher (publisher.h) encode every watched character once per
// (format, observed clock) on the ThreadPool and fan the shared encodings out to each due stream;
// each stream has one write in flight and a single latest-wins pending frame (stream_registry.h),
// so memory stays bounded whatever a client does. Logs: log.h (stderr, rate-limited).
//
// The pieces: auth.h (tokens, ownership), rpc_validation.h (request values), server_limits.h (ranges),
// type_catalogue.h (served types), director.h (the demo), publisher.h, stream_registry.h,
// service.h; this file is the glue (io thread, tick timer, signals, snapshots, start/stop).
//
// Lifecycle: start() binds and starts serving (returns the bound port); run() blocks until
// SIGINT/SIGTERM or request_shutdown() (SIGHUP only re-reads the token file), then ends every
// stream with UNAVAILABLE, writes the snapshot when configured, shuts gRPC down (with a
// deadline) from the calling thread, which is neither a gRPC reaction thread nor the io thread,
// and returns.

#include <memory>
#include <string>
#include <vector>

#include "guff/base/result.h"

namespace guff::server {

struct ServerOptions {
  std::string listen = "127.0.0.1:7777";  // HOST:PORT; port 0 picks a free one
  double tick_rate = 60.0;                // world ticks per second
  double max_fps = 120.0;                 // streams reporting more are served at this rate
  int max_streams = 256;
  int max_characters = 20000;  // live characters; Spawn beyond is RESOURCE_EXHAUSTED
  // Admission (docs/network.md "Admission"): Spawn is refused with RESOURCE_EXHAUSTED when the
  // world's measured cost (world/tick_cost.h) with one more character of the type would exceed
  // this share of the tick budget (1 / tick_rate); 0 turns the check off. The rest of the tick
  // is for encoding and fan-out.
  double tick_budget_share = 0.75;
  int world_threads = 1;
  bool demo = false;  // a dozen soldiers and a wandering, shooting enemy
  int demo_soldiers = 12;
  std::vector<std::string> tokens;  // empty: no authentication (unless token_file is set)
  // One token per line (read_token_file, guffd_config.h): read at start() in place of `tokens`
  // and again on SIGHUP (a file that no longer reads keeps the tokens in use; see auth.h).
  std::string token_file;
  std::string tls_cert, tls_key;  // PEM files; both or neither
  std::string snapshot_out;       // written at shutdown when not empty
  double snapshot_every = 0.0;    // > 0: snapshot_out also every this many seconds (snapshot_writer.h)
  std::string snapshot_in;        // loaded at start when not empty
  // A binary snapshot call (GetSnapshot with include_binary, DownloadSnapshot) running longer is
  // cancelled (snapshot_download.h), so a client that stops reading frees its slot.
  double snapshot_download_seconds = 120.0;
  std::vector<std::string> type_files;  // character configurations (JSON) to load besides the soldier
  std::string log_level = "info";       // trace|debug|info|warn|error|off (stderr; log.h)
  // The browser viewer (http_server.h): "HOST:PORT" (port 0 picks one), "off", or "" for the
  // default: with `demo` on the gRPC host at its port + 1 (any free port when that is taken), else off.
  std::string http;
  std::string web_root;  // the viewer's files; empty: default_web_root() (http_server.h)
};

class GuffServer {
 public:
  explicit GuffServer(ServerOptions options);
  ~GuffServer();
  GuffServer(const GuffServer&) = delete;
  GuffServer& operator=(const GuffServer&) = delete;

  // Builds the world, binds and starts serving; the bound port, or what went wrong.
  Result<int> start();
  // Blocks until a signal or request_shutdown(), then shuts down cleanly (see above).
  void run();
  // Thread-safe; run() returns soon after.
  void request_shutdown();
  // After start(): the viewer's "http://HOST:PORT/" (https with TLS), or "" when it is off.
  std::string viewer_url() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace guff::server
