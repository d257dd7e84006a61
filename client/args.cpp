#include "args.h"

namespace guff::cli {

Args::Args(int argc, char** argv, int first, std::set<std::string> value_flags, std::set<std::string> bool_flags) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string name = a.substr(2), value;
      bool has_value = false;
      if (const auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      if (value_flags.count(name)) {
        if (!has_value) {
          if (i + 1 >= argc) { error_ = "--" + name + " needs a value"; return; }
          value = argv[++i];
        }
        flags_.emplace_back(name, value);
      } else if (bool_flags.count(name)) {
        if (has_value) { error_ = "--" + name + " takes no value"; return; }
        flags_.emplace_back(name, "");
      } else {
        error_ = "unknown option --" + name;
        return;
      }
    } else {
      positional_.push_back(a);
    }
  }
}

bool Args::has(const std::string& flag) const {
  for (const auto& [k, v] : flags_) if (k == flag) return true;
  return false;
}

std::optional<std::string> Args::get(const std::string& flag) const {
  std::optional<std::string> r;
  for (const auto& [k, v] : flags_) if (k == flag) r = v;
  return r;
}

std::vector<std::string> Args::all(const std::string& flag) const {
  std::vector<std::string> r;
  for (const auto& [k, v] : flags_) if (k == flag) r.push_back(v);
  return r;
}

}  // namespace guff::cli
