// guffd: the Guff server. Holds authoritative characters and streams their animation to clients
// (proto/guff/v1/guff.proto; docs/network.md).
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "args.h"
#include "guff_server.h"
#include "guffd_config.h"

namespace {

constexpr const char* kUsage = R"(guffd — the Guff character-animation server

usage: guffd [--config FILE] [--print-config] [--listen HOST:PORT] [--tick-rate HZ]
             [--max-fps FPS] [--max-streams N] [--demo | --no-demo] [--demo-soldiers N]
             [--token-file FILE] [--tls-cert PEM --tls-key PEM]
             [--snapshot-in FILE] [--snapshot-out FILE] [--threads N] [--types A.json,B.json]

  --config FILE        read the settings from a JSON file (keys as below with '_' for '-',
                       e.g. {"tick_rate": 30, "token_file": "tokens.txt"}; relative paths
                       resolve against the file's directory); flags override the file
  --print-config       print the effective settings as a config file and exit

  --listen HOST:PORT   where to serve (default 127.0.0.1:7777; port 0 picks a free port)
  --tick-rate HZ       world ticks per second (default 60)
  --max-fps FPS        the highest rate a stream is served at (default 120)
  --max-streams N      concurrent streams (default 256)
  --demo               a dozen sample soldiers and an enemy that wanders and shoots
                       (--demo-soldiers N of them, default 12; --no-demo overrides a file)
  --token-file FILE    one token per line; clients send 'authorization: Bearer TOKEN'
  --tls-cert/--tls-key PEM files: serve TLS
  --snapshot-in FILE   load a world snapshot at start; --snapshot-out: write one at shutdown
  --threads N          threads that tick the world and encode its frames (default 1)
  --types A.json,...   character configurations (as `guff tune plan` writes them, with their
                       md5mesh/md5anims) to serve besides the built-in soldier

Prints "listening on HOST:PORT" once serving; SIGINT/SIGTERM end it cleanly.
)";

}  // namespace

int main(int argc, char** argv) {
  std::set<std::string> value_flags = {"config"}, bool_flags = {"help", "print-config"};
  for (const std::string& f : guff::server::guffd_value_flags()) value_flags.insert(f);
  for (const std::string& f : guff::server::guffd_bool_flags()) bool_flags.insert(f);
  guff::cli::Args args(argc, argv, 1, value_flags, bool_flags);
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
  // The file first, then the flags over it, then the checks across settings.
  guff::server::GuffdConfig config;
  const std::string config_file = args.get("config").value_or("");
  auto fail = [](const guff::Error& e) {
    std::fprintf(stderr, "guffd: %s\n", e.to_string().c_str());
    return 1;
  };
  if (!config_file.empty()) {
    auto loaded = guff::server::load_guffd_config(config_file);
    if (!loaded.ok()) return fail(loaded.error());
    config = std::move(*loaded);
  }
  for (const std::string& f : guff::server::guffd_value_flags()) {
    if (auto v = args.get(f)) {
      if (auto applied = guff::server::apply_guffd_flag(config, f, *v); !applied.ok()) return fail(applied.error());
    }
  }
  for (const std::string& f : guff::server::guffd_bool_flags()) {
    if (!args.has(f)) continue;
    if (auto applied = guff::server::apply_guffd_flag(config, f, ""); !applied.ok()) return fail(applied.error());
  }
  if (auto checked = guff::server::check_guffd_config(config, config_file); !checked.ok()) return fail(checked.error());
  if (args.has("print-config")) {
    std::fputs(guff::server::guffd_config_json(config).c_str(), stdout);
    return 0;
  }
  std::vector<std::string> tokens;
  if (!config.token_file.empty()) {
    auto read = guff::server::read_token_file(config.token_file);
    if (!read.ok()) return fail(read.error());
    tokens = std::move(*read);
  }
  guff::server::ServerOptions o = guff::server::to_server_options(config, std::move(tokens));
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
