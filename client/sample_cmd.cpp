// guff sample: writes the built-in sample soldier as real MD5 files.
#include <cstdio>

#include "args.h"
#include "commands.h"
#include "guff/config/sample_character.h"
#include "guff/sample/soldier.h"

namespace guff::cli {

int sample_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, {}, {"help", "quiet"});
  if (args.has("help")) {
    std::puts("usage: guff sample [DIR] [--quiet]\n  writes soldier.md5mesh, its md5anims and soldier.character.json into DIR (default ./guff-sample)");
    return 0;
  }
  if (!args.ok() || args.positional().size() > 1) {
    std::fprintf(stderr, "guff sample: %s\n", args.ok() ? "expected at most one directory" : args.error().c_str());
    return 1;
  }
  const std::string dir = args.positional().empty() ? "guff-sample" : args.positional()[0];
  auto written = sample::write_soldier(dir);
  if (!written) {
    std::fprintf(stderr, "guff sample: %s\n", written.error().to_string().c_str());
    return 1;
  }
  // The configuration made by the tuning code (guff tune check passes on it).
  auto config = config::write_sample_character(sample::make_soldier(), dir);
  if (!config) {
    std::fprintf(stderr, "guff sample: %s\n", config.error().to_string().c_str());
    return 1;
  }
  written->push_back(*config);
  if (!args.has("quiet"))
    for (const auto& path : *written) std::printf("%s\n", path.c_str());
  return 0;
}

}  // namespace guff::cli
