#pragma once
// A small, strict command-line reader: positional arguments and --flags with or without values.
// Unknown flags are errors (a typo must not be silently ignored).

#include <optional>
#include <set>
#include <string>
#include <vector>

namespace guff::cli {

class Args {
 public:
  // value_flags take a value (--anim X or --anim=X); bool_flags do not.
  Args(int argc, char** argv, int first, std::set<std::string> value_flags, std::set<std::string> bool_flags);

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& flag) const;
  std::optional<std::string> get(const std::string& flag) const;
  // Every value given for a repeatable flag, in order.
  std::vector<std::string> all(const std::string& flag) const;

 private:
  std::vector<std::pair<std::string, std::string>> flags_;
  std::vector<std::string> positional_;
  std::string error_;
};

}  // namespace guff::cli
