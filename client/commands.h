#pragma once
// The guff subcommands. Each takes the whole argv and the index of its first own argument, and
// returns the process exit code (0 success, 1 error; a command may document others).

namespace guff::cli {

int inspect_main(int argc, char** argv, int first);
int sample_main(int argc, char** argv, int first);
// guff tune analyze|plan|reduce|check|plot (check exits 0 clean, 2 warnings, 1 errors).
int tune_main(int argc, char** argv, int first);

// Online commands (guffd over gRPC; client/online.cpp). Common flags: --server HOST:PORT
// (default 127.0.0.1:7777), --token TOKEN.
int spawn_main(int argc, char** argv, int first);
int despawn_main(int argc, char** argv, int first);
int event_main(int argc, char** argv, int first);
int snapshot_main(int argc, char** argv, int first);
int watch_main(int argc, char** argv, int first);
int load_main(int argc, char** argv, int first);
// guff record: one Stream written to a recording file; guff replay: a recording read back
// (client/record.cpp; the file format is client/recording.h).
int record_main(int argc, char** argv, int first);
int replay_main(int argc, char** argv, int first);

}  // namespace guff::cli
