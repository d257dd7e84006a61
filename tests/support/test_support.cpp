#include "support/test_support.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace guff::test {

std::string md5_data_dir() {
  const std::string dir = std::string(GUFF_SHARED_DIR) + "/data/md5";
  std::error_code ec;
  return std::filesystem::is_directory(dir, ec) ? dir : std::string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {
struct TempDirs {
  std::vector<std::string> dirs;
  ~TempDirs() {
    for (const auto& d : dirs) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }
};
TempDirs& temp_dirs() {
  static TempDirs t;
  return t;
}
}  // namespace

std::string temp_dir(const std::string& tag) {
  std::string pattern = (std::filesystem::temp_directory_path() / ("guff-" + tag + "-XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const char* made = mkdtemp(buf.data());
  EXPECT_NE(made, nullptr) << "mkdtemp failed for " << pattern;
  std::string dir = made ? made : "";
  if (!dir.empty()) temp_dirs().dirs.push_back(dir);
  return dir;
}

int run_command(const std::string& command, std::string* out, std::string* err) {
  std::string full = command;
  std::string err_file;
  if (err) {
    err_file = temp_dir("stderr") + "/err.txt";
    full += " 2>" + err_file;
  }
  FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buf[65536];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) text.append(buf, n);
  const int status = pclose(pipe);
  if (out) *out = std::move(text);
  if (err) *err = read_file(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string bin_path(const std::string& name) { return std::string(GUFF_BIN_DIR) + "/" + name; }

}  // namespace guff::test
