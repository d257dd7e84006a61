#pragma once
// Helpers shared by the tests: where the real data is, reading files, running the CLI.

#include <gtest/gtest.h>

#include <string>

namespace guff::test {

// ../shared/data/md5 beside the repository, or "" when it is absent.
std::string md5_data_dir();
// Reads a whole file; fails the current test when it cannot.
std::string read_file(const std::string& path);
// A fresh empty directory under the system temp dir, removed at process exit.
std::string temp_dir(const std::string& tag);
// Runs a command through the shell; returns its exit status and fills stdout (stderr goes to err
// when non-null).
int run_command(const std::string& command, std::string* out, std::string* err = nullptr);
// Path of a binary built by this build (build/<preset>/bin/NAME).
std::string bin_path(const std::string& name);

}  // namespace guff::test

// Skips the test with a clear message when ../shared/data/md5 is not there.
#define GUFF_REQUIRE_MD5_DATA()                                                             \
  do {                                                                                      \
    if (::guff::test::md5_data_dir().empty())                                               \
      GTEST_SKIP() << "../shared/data/md5 is absent: real-asset test skipped (see README)"; \
  } while (0)
