#pragma once
// The guff subcommands. Each takes the whole argv and the index of its first own argument, and
// returns the process exit code (0 success, 1 error; a command may document others).

namespace guff::cli {

int inspect_main(int argc, char** argv, int first);
int sample_main(int argc, char** argv, int first);
// guff tune analyze|plan|reduce|check|plot (check exits 0 clean, 2 warnings, 1 errors).
int tune_main(int argc, char** argv, int first);

}  // namespace guff::cli
