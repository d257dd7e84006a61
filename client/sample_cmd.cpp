// guff sample: writes the built-in sample soldier as real MD5 files.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "guff/config/sample_character.h"
#include "guff/sample/soldier.h"

namespace guff::cli {

namespace {

struct SampleFlags {
  std::string dir = "guff-sample";
  bool quiet = false;
};

int sample_run(const SampleFlags& o) {
  const std::string& dir = o.dir;
  auto written = sample::write_soldier(dir);
  if (!written) return fail("guff sample", written.error().to_string());
  // The configuration made by the tuning code (guff tune check passes on it).
  auto config = config::write_sample_character(sample::make_soldier(), dir);
  if (!config) return fail("guff sample", config.error().to_string());
  written->push_back(*config);
  if (!o.quiet)
    for (const auto& path : *written) std::printf("%s\n", path.c_str());
  return 0;
}

constexpr CommandInfo kSample{
    "sample",
    "writes the built-in sample soldier (md5mesh + md5anims) into DIR (default: ./guff-sample)\n"
    "and its configuration soldier.character.json",
    "offline commands (no server needed)"};

}  // namespace

void add_sample(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<SampleFlags>();
  CLI::App* cmd = add_command(app, kSample, chosen, o, sample_run);
  cmd->add_option("DIR", o->dir, "where to write (default ./guff-sample)");
  cmd->add_flag("--quiet", o->quiet, "do not list the files written");
}

}  // namespace guff::cli
