// guff/base/atomic_file.h (POSIX).
#include "guff/base/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace guff {
namespace {

namespace fs = std::filesystem;

std::string why(const char* step) { return std::string(step) + ": " + std::strerror(errno); }

// Permissions of a new file: 0666 less the process's umask, read from /proc (umask(2) cannot
// read it without changing it, which would race with other threads creating files).
mode_t new_file_mode() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(0666 & ~std::strtoul(line.c_str() + 6, nullptr, 8));
  return 0644;
}

// The test hook (atomic_file.h): how many bytes to write before SIGKILL, or a step name.
struct KillPoint {
  bool set = false;
  size_t bytes = SIZE_MAX;  // within the data
  bool after_sync = false, after_rename = false;
};

KillPoint kill_point() {
  KillPoint k;
  const char* v = std::getenv("GUFF_TEST_KILL_WRITE_AT");
  if (v == nullptr || *v == '\0') return k;
  k.set = true;
  if (std::strcmp(v, "synced") == 0) k.after_sync = true;
  else if (std::strcmp(v, "renamed") == 0) k.after_rename = true;
  else k.bytes = static_cast<size_t>(std::strtoull(v, nullptr, 10));
  return k;
}

[[noreturn]] void die() {
  ::raise(SIGKILL);
  std::abort();  // not reached
}

bool write_all(int fd, const uint8_t* p, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

}  // namespace

Result<bool> write_file_atomic(const std::string& path, std::span<const uint8_t> bytes) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string temp = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = ::mkostemp(temp.data(), O_CLOEXEC);
  if (fd < 0) return Error{path, 0, 0, "cannot write file: " + why("creating a temporary file beside it")};
  struct stat old {};
  const mode_t mode = ::stat(path.c_str(), &old) == 0 ? (old.st_mode & 07777) : new_file_mode();
  const KillPoint kill = kill_point();
  const auto fail = [&](const char* step) -> Result<bool> {
    const std::string reason = why(step);
    ::close(fd);
    ::unlink(temp.c_str());
    return Error{path, 0, 0, "cannot write file: " + reason + " (the previous file, if any, is unchanged)"};
  };
  if (::fchmod(fd, mode) != 0) return fail("setting permissions");
  const size_t first = kill.set ? std::min(kill.bytes, bytes.size()) : bytes.size();
  if (!write_all(fd, bytes.data(), first)) return fail("writing");
  if (kill.set && kill.bytes < SIZE_MAX && !kill.after_sync && !kill.after_rename) die();
  if (!write_all(fd, bytes.data() + first, bytes.size() - first)) return fail("writing");
  if (::fsync(fd) != 0) return fail("fsync");
  if (::close(fd) != 0) {
    const std::string reason = why("close");
    ::unlink(temp.c_str());
    return Error{path, 0, 0, "cannot write file: " + reason + " (the previous file, if any, is unchanged)"};
  }
  if (kill.after_sync) die();
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string reason = why("rename");
    ::unlink(temp.c_str());
    return Error{path, 0, 0, "cannot write file: " + reason + " (the previous file, if any, is unchanged)"};
  }
  if (kill.after_rename) die();
  // The rename is durable once the directory is; a directory that cannot be opened or synced
  // (some file systems refuse) leaves the new file in place, complete.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

Result<bool> write_file_atomic(const std::string& path, std::string_view text) {
  return write_file_atomic(path, std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

}  // namespace guff
