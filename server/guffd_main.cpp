// guffd: the Guff server. Holds authoritative characters and streams their animation to clients
// (proto/guff/v1/guff.proto; docs/network.md).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "guff_server.h"
#include "guffd_config.h"
#include "guffd_flags.h"

namespace {

constexpr const char* kAbout = "guffd — the Guff character-animation server";
constexpr const char* kFooter = R"(The settings come from --config FILE (JSON, keys as the flags with '_' for '-', e.g.
{"tick_rate": 30, "token_file": "tokens.txt"}; relative paths resolve against the file's
directory), then from the flags over it in command-line order (the last of repeated or opposite
flags wins; relative paths against the working directory). --print-config prints the result as
a config file and exits.

Prints "viewer at http://HOST:PORT/" when it serves the browser viewer (--http; on with --demo),
then "listening on HOST:PORT" once serving; SIGINT/SIGTERM end it cleanly; SIGHUP re-reads the
token file (streams stay open; new calls use the new tokens).)";

int fail(const std::string& message) {
  std::fprintf(stderr, "guffd: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(kAbout, "guffd");
  app.allow_extras();  // reported below, in our words
  app.set_help_flag("-h,--help", "this help");
  app.footer(kFooter);
  std::string config_file;
  bool print_config = false;
  app.add_option("--config", config_file, "read the settings from a JSON file first")->type_name("FILE")->take_last();
  app.add_flag("--print-config", print_config, "print the effective settings as a config file and exit");
  // Every setting's flag keeps all its values: they are applied below in the order given.
  std::map<const CLI::Option*, std::string> setting_of;
  for (const guff::server::GuffdFlag& f : guff::server::guffd_flags()) {
    CLI::Option* o = f.kind == guff::server::GuffdFlag::Kind::kSwitch
                         ? app.add_flag("--" + f.name, f.help)
                         : app.add_option("--" + f.name, f.help)->type_name(f.value_name);
    o->group("Settings")->take_all();
    setting_of[o] = f.name;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    return fail(std::string(e.what()) + " (see 'guffd --help')");
  }
  if (const auto extras = app.remaining(); !extras.empty()) {
    const std::string& x = extras.front();
    return fail(x.size() > 1 && x[0] == '-' ? "unknown option " + x.substr(0, x.find('='))
                                            : "unexpected argument '" + x + "'");
  }
  // The settings' flags in command-line order, each with its value.
  std::vector<std::pair<std::string, std::string>> flags;
  std::map<const CLI::Option*, size_t> used;
  for (const CLI::Option* o : app.parse_order()) {
    const auto it = setting_of.find(o);
    if (it == setting_of.end()) continue;
    const size_t i = used[o]++;
    const bool has_value = o->get_type_size() > 0 && i < o->results().size();
    flags.emplace_back(it->second, has_value ? o->results()[i] : std::string());
  }
  // The file first, then the flags over it, then the checks across settings.
  guff::server::GuffdConfig config;
  if (!config_file.empty()) {
    auto loaded = guff::server::load_guffd_config(config_file);
    if (!loaded.ok()) return fail(loaded.error().to_string());
    config = std::move(*loaded);
  }
  if (auto applied = guff::server::apply_guffd_flags(config, flags); !applied.ok())
    return fail(applied.error().to_string());
  auto fail_with = [](const guff::Error& e) { return fail(e.to_string()); };
  if (auto checked = guff::server::check_guffd_config(config, config_file); !checked.ok())
    return fail_with(checked.error());
  if (print_config) {
    std::fputs(guff::server::guffd_config_json(config).c_str(), stdout);
    return 0;
  }
  // The server reads the token file (at start, and again on SIGHUP).
  guff::server::ServerOptions o = guff::server::to_server_options(config, {});
  const std::string listen = o.listen;
  guff::server::GuffServer server(std::move(o));
  auto port = server.start();
  if (!port.ok()) {
    std::fprintf(stderr, "guffd: %s\n", port.error().to_string().c_str());
    return 1;
  }
  const std::string host = listen.substr(0, listen.rfind(':'));
  // The viewer's line first: whoever waits for "listening on" then has both.
  if (const std::string url = server.viewer_url(); !url.empty()) std::printf("viewer at %s\n", url.c_str());
  std::printf("listening on %s:%d\n", host.c_str(), *port);
  std::fflush(stdout);
  server.run();
  std::printf("guffd: stopped\n");
  // Everything that must outlive the process is done: streams ended with a status, the snapshot
  // written, the log flushed. Exit without destroying `server`: its gRPC server's destructor
  // shuts gRPC's library down, which joins gRPC's executor thread, and that thread can sit in a
  // poll until a transport timer of a client still connected fires (seen: 7-10 s after "stopped"
  // on a loaded machine, so SIGTERM took over 10 s). std::exit flushes stdio and runs static
  // destructors; `server` stays reachable from this stack, so LeakSanitizer reports no leak.
  std::exit(0);
}
