#pragma once
// The guff command line on CLI11: strict numeric options with range checks, the flags several
// commands share (defined here once, so the same thing has the same name everywhere), our help
// layout, and the driver that parses, reports errors as "guff COMMAND: message" (exit 1) and runs
// the chosen command. The online commands' connection flags are in online_common.h.
#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "guff/base/result.h"

namespace guff::cli {

// What a chosen (sub)command does once the whole command line has parsed cleanly; returns the exit code.
using Command = std::function<int()>;

// A numeric option's accepted values. Values are read strictly: the whole text must be the number
// (" 5", "5x", "0x10", "nan", "inf" and, for integers, "1.5" or "1e3" are errors).
struct NumberSpec {
  double lo = 0.0, hi = 0.0;
  bool lo_open = false, hi_open = false;  // (lo, ...] instead of [lo, ...]
  bool integer = false;
  // The error texts: "--X needs <needs>, got 'v'" for text that is no number, "--X must be
  // <must>, got 'v'" for one out of range. Empty: "a number"/"an integer" and the interval.
  std::string needs = {}, must = {};
};
// Strict parse; nullopt unless `text` is exactly one finite number (an integer when `integer`).
std::optional<double> parse_number(const std::string& text, bool integer);
// The range text of a spec, e.g. "in (0, 1000]".
std::string range_text(const NumberSpec& spec);
// The error for `text` given to `flag` ("--fps"), or "" when it is accepted.
std::string check_number(const std::string& flag, const std::string& text, const NumberSpec& spec, double& out);

// Adds --NAME VALUE (or the positional NAME when it starts with a capital letter, "ID"), a number
// checked against `spec`, stored into `out` (the last one given wins).
CLI::Option* add_number(CLI::App& app, const std::string& name, double& out, const NumberSpec& spec,
                        const std::string& help, const std::string& type_name = "N");
// The same for integers (spec.integer is implied).
CLI::Option* add_integer(CLI::App& app, const std::string& name, long long& out, NumberSpec spec,
                         const std::string& help, const std::string& type_name = "N");
// A string option whose text is checked by `check` (returns the error, "" when fine) as it is read.
CLI::Option* add_text(CLI::App& app, const std::string& name, std::string& out, const std::string& help,
                      const std::string& type_name, std::function<std::string(const std::string&)> check = {});

// The shared flags: --json, -o/--output FILE (required when `required`), --fps, --seconds.
CLI::Option* add_json(CLI::App& app, bool& json, const std::string& help = "machine-readable output (JSON)");
CLI::Option* add_output(CLI::App& app, std::string& path, const std::string& help,
                        const std::string& type_name = "FILE", bool required = true);
CLI::Option* add_fps(CLI::App& app, double& fps, const std::string& help);
CLI::Option* add_seconds(CLI::App& app, double& seconds, const std::string& help);

// The message when required `opt` is not given (default "-o FILE is required"); returns opt.
CLI::Option* when_missing(CLI::Option* opt, std::string message);

// A subcommand of `parent` with our conventions (extras reported by us, help on -h/--help).
// `group` heads the list it appears under in the parent's help.
CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description,
                      const std::string& group);
// The same, and `run` becomes the chosen command once the whole command line has parsed with this
// subcommand in it (`run` usually holds the shared flags object the options write into).
CLI::App* add_command(CLI::App& parent, const std::string& name, const std::string& description,
                      const std::string& group, Command& chosen, Command run);

// What a subcommand is: its name, its help paragraph and the group of the parent's help it is
// listed under.
struct CommandInfo {
  const char* name;
  const char* description;
  const char* group;
};
// The same for a command whose options write into `flags`: once chosen, it runs run(*flags).
template <class Flags>
CLI::App* add_command(CLI::App& parent, const CommandInfo& info, Command& chosen, std::shared_ptr<Flags> flags,
                      int (*run)(const Flags&)) {
  return add_command(parent, info.name, info.description, info.group, chosen, [flags, run] { return run(*flags); });
}

// One line: the command with its positionals and options, e.g.
// "record [--fps N] [--format F] ... -o FILE" (options of group "Connection" are left out).
std::string synopsis(const CLI::App& app);

// The root application "guff" with our help formatter.
void setup_root(CLI::App& app);

// Prints "COMMAND: message" on stderr (COMMAND as "guff record"); returns 1.
int fail(const std::string& command, const std::string& message);

// Clip::build's error for an anim that does not fit a mesh, as one line:
// "ANIM:LINE:COL: does not fit MESH: what differs" (the anim's numJoints or hierarchy line).
std::string does_not_fit(const Error& clip_error, const std::string& mesh_path);

// Writes `text` to `path` (replacing the file); on failure prints "COMMAND: cannot write PATH" on
// stderr and returns false.
bool write_file(const std::string& command, const std::string& path, const std::string& text);

// Parses argv into `app` (whose commands set `chosen` from their callbacks) and runs the chosen
// command. "help", "-h" and "--help" print help (exit 0); a command with subcommands given none
// prints its help on stderr (exit 1); any parse error prints "guff CMD: message" (exit 1).
int run(CLI::App& app, int argc, char** argv, Command& chosen);

}  // namespace guff::cli
