#pragma once
// guffd's command-line flags for its settings: one flag per setting of the config file (the key
// with '-' for '_', e.g. --tick-rate for "tick_rate"; --demo / --no-demo for the boolean), applied
// over the file's settings in command-line order, so the last of repeated or opposite flags wins.
// Each flag is checked exactly as the file's key is (server/guffd_config.h), with the flag named
// in the message: "--threads: expected an integer, got 1.5". Relative paths resolve against the
// working directory. Parsing argv (CLI11) is guffd_main.cpp's; this part is plain data.
#include <string>
#include <utility>
#include <vector>

#include "guff/base/result.h"
#include "guffd_config.h"

namespace guff::server {

struct GuffdFlag {
  enum class Kind { kText, kNumber, kList, kSwitch };
  std::string name;  // without "--"
  Kind kind;
  std::string value_name;  // in help, e.g. "HZ"; empty for a switch
  std::string help;
};

// Every setting's flag(s), in help order (not --config, --print-config or --help).
const std::vector<GuffdFlag>& guffd_flags();
// Their names (without "--"): those taking a value, and the switches ("demo", "no-demo").
std::vector<std::string> guffd_value_flags();
std::vector<std::string> guffd_bool_flags();

// Applies one flag (a name from guffd_flags(); switches take an empty value). On an error the
// configuration is unchanged.
Result<bool> apply_guffd_flag(GuffdConfig& config, const std::string& flag, const std::string& value);
// Applies (flag, value) pairs in order (the command line's): later ones override earlier ones.
// Stops at the first error.
Result<bool> apply_guffd_flags(GuffdConfig& config, const std::vector<std::pair<std::string, std::string>>& flags);

}  // namespace guff::server
