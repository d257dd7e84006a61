// guff sample: writes the built-in sample soldier as real MD5 files.
#include <cstdio>

#include "args.h"
#include "commands.h"
#include "guff/sample/soldier.h"

namespace guff::cli {

int sample_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, {}, {"help", "quiet"});
  if (args.has("help")) {
    std::puts("usage: guff sample [DIR] [--quiet]\n  writes soldier.md5mesh and its md5anims into DIR (default ./guff-sample)");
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
  if (!args.has("quiet"))
    for (const auto& path : *written) std::printf("%s\n", path.c_str());
  return 0;
}

}  // namespace guff::cli
