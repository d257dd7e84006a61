// guffd: the Guff server. Holds authoritative characters and streams their animation to clients
// (proto/guff/v1/guff.proto; docs/network.md).
#include <cstdio>
#include <fstream>
#include <string>

#include "args.h"
#include "guff_server.h"

namespace {

constexpr const char* kUsage = R"(guffd — the Guff character-animation server

usage: guffd [--listen HOST:PORT] [--tick-rate HZ] [--max-fps FPS] [--max-streams N]
             [--demo] [--token-file FILE] [--tls-cert PEM --tls-key PEM]
             [--snapshot-in FILE] [--snapshot-out FILE] [--threads N]

  --listen HOST:PORT   where to serve (default 127.0.0.1:7777; port 0 picks a free port)
  --tick-rate HZ       world ticks per second (default 60)
  --max-fps FPS        the highest rate a stream is served at (default 120)
  --max-streams N      concurrent streams (default 256)
  --demo               a dozen sample soldiers and an enemy that wanders and shoots
  --token-file FILE    one token per line; clients send 'authorization: Bearer TOKEN'
  --tls-cert/--tls-key PEM files: serve TLS
  --snapshot-in FILE   load a world snapshot at start; --snapshot-out: write one at shutdown
  --threads N          threads that tick the world (default 1)

Prints "listening on HOST:PORT" once serving; SIGINT/SIGTERM end it cleanly.
)";

bool parse_number(const std::string& s, double& out) {
  try {
    size_t used = 0;
    out = std::stod(s, &used);
    return used == s.size();
  } catch (...) {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  guff::cli::Args args(argc, argv, 1,
                       {"listen", "tick-rate", "max-fps", "max-streams", "token-file", "tls-cert", "tls-key",
                        "snapshot-in", "snapshot-out", "threads", "demo-soldiers"},
                       {"demo", "help"});
  if (!args.ok()) {
    std::fprintf(stderr, "guffd: %s\n%s", args.error().c_str(), kUsage);
    return 1;
  }
  if (args.has("help")) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (!args.positional().empty()) {
    std::fprintf(stderr, "guffd: unexpected argument '%s'\n", args.positional()[0].c_str());
    return 1;
  }
  guff::server::ServerOptions o;
  o.listen = args.get("listen").value_or(o.listen);
  o.demo = args.has("demo");
  struct NumberFlag {
    const char* flag;
    double* out;
  };
  double max_streams = o.max_streams, threads = o.world_threads, demo_soldiers = o.demo_soldiers;
  for (NumberFlag f : {NumberFlag{"--tick-rate", &o.tick_rate}, NumberFlag{"--max-fps", &o.max_fps},
                       NumberFlag{"--max-streams", &max_streams}, NumberFlag{"--threads", &threads},
                       NumberFlag{"--demo-soldiers", &demo_soldiers}}) {
    if (auto v = args.get(f.flag + 2)) {
      if (!parse_number(*v, *f.out)) {
        std::fprintf(stderr, "guffd: %s needs a number, got '%s'\n", f.flag, v->c_str());
        return 1;
      }
    }
  }
  if (max_streams < 1 || max_streams > 100000 || threads < 1 || threads > 64 || demo_soldiers < 0 ||
      demo_soldiers > 10000) {
    std::fprintf(stderr, "guffd: --max-streams in 1..100000, --threads in 1..64, --demo-soldiers in 0..10000\n");
    return 1;
  }
  o.max_streams = static_cast<int>(max_streams);
  o.world_threads = static_cast<int>(threads);
  o.demo_soldiers = static_cast<int>(demo_soldiers);
  o.tls_cert = args.get("tls-cert").value_or("");
  o.tls_key = args.get("tls-key").value_or("");
  o.snapshot_in = args.get("snapshot-in").value_or("");
  o.snapshot_out = args.get("snapshot-out").value_or("");
  if (auto path = args.get("token-file")) {
    std::ifstream in(*path);
    if (!in) {
      std::fprintf(stderr, "guffd: cannot read the token file '%s'\n", path->c_str());
      return 1;
    }
    std::string line;
    while (std::getline(in, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
      if (!line.empty() && line[0] != '#') o.tokens.push_back(line);
    }
    if (o.tokens.empty()) {
      std::fprintf(stderr, "guffd: the token file '%s' holds no token\n", path->c_str());
      return 1;
    }
  }
  const bool open = o.tokens.empty();
  const std::string listen = o.listen;
  guff::server::GuffServer server(std::move(o));
  auto port = server.start();
  if (!port.ok()) {
    std::fprintf(stderr, "guffd: %s\n", port.error().to_string().c_str());
    return 1;
  }
  if (open) {
    std::fprintf(stderr,
                 "guffd: WARNING: NO AUTHENTICATION (no --token-file): anyone who can reach %s may spawn, "
                 "command and watch characters. Use this only on loopback or for the demo.\n",
                 listen.c_str());
  }
  const std::string host = listen.substr(0, listen.rfind(':'));
  std::printf("listening on %s:%d\n", host.c_str(), *port);
  std::fflush(stdout);
  server.run();
  std::printf("guffd: stopped\n");
  return 0;
}
