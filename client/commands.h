#pragma once
// The guff subcommands. Each add_* function adds its subcommand(s) to the root application with
// their flags; a subcommand's callback sets `chosen` to what runs it (after the whole command line
// parsed cleanly), which returns the exit code (0 success, 1 error; a command may document others).
#include "cli.h"

namespace guff::cli {

// Offline: inspect, sample, tune analyze|plan|reduce|check|plot (check exits 0 clean, 2
// warnings, 1 errors).
void add_inspect(CLI::App& app, Command& chosen);
void add_sample(CLI::App& app, Command& chosen);
void add_tune(CLI::App& app, Command& chosen);

// Online (guffd over gRPC; client/online.cpp): spawn, despawn, event, snapshot, watch, and
// (add_online calls it last) load, client/load.cpp.
void add_online(CLI::App& app, Command& chosen);
void add_load(CLI::App& app, Command& chosen);
// guff record: one Stream written to a recording file; guff replay: a recording read back
// (client/record.cpp; the file format is guff/wire/recording.h).
void add_record(CLI::App& app, Command& chosen);
void add_replay(CLI::App& app, Command& chosen);

}  // namespace guff::cli
