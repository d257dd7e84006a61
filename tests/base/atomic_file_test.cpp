// write_file_atomic (guff/base/atomic_file.h): replaces a file whole, keeps its permissions,
// leaves no temporary behind and the old file untouched on failure. The crash cases (SIGKILL at
// every step) are tests/net/snapshot_kill_test.cpp, against the real guffd.
#include "guff/base/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"

namespace guff::test {
namespace {

namespace fs = std::filesystem;

size_t entries(const std::string& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicFile, WritesAndReplacesWholeLeavingNoTemporary) {
  const std::string dir = temp_dir("atomic-file");
  const std::string path = dir + "/out.txt";
  ASSERT_TRUE(write_file_atomic(path, std::string_view("first version\n")).ok());
  EXPECT_EQ(read_file(path), "first version\n");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  const std::vector<uint8_t> bytes = {0, 1, 2, 255};
  ASSERT_TRUE(write_file_atomic(path, bytes).ok());
  EXPECT_EQ(read_file(path), std::string("\0\1\2\xff", 4));
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);  // the replaced file's permissions
  EXPECT_EQ(entries(dir), 1u);          // no ".out.txt.tmp-*" left
  ASSERT_TRUE(write_file_atomic(path, std::string_view("")).ok());
  EXPECT_EQ(read_file(path), "");
}

TEST(AtomicFile, AFailedWriteNamesTheFileAndKeepsTheOldOne) {
  const std::string dir = temp_dir("atomic-fail");
  auto missing = write_file_atomic(dir + "/no/such/dir/x.snap", std::string_view("x"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().to_string().rfind(dir + "/no/such/dir/x.snap: cannot write file: ", 0), 0u)
      << missing.error().to_string();
  // A directory where the file should be: the rename fails, the directory stays, no temporary.
  fs::create_directory(dir + "/taken");
  std::ofstream(dir + "/taken/keep") << "kept";
  auto taken = write_file_atomic(dir + "/taken", std::string_view("new"));
  ASSERT_FALSE(taken.ok());
  EXPECT_NE(taken.error().message.find("the previous file, if any, is unchanged"), std::string::npos);
  EXPECT_EQ(read_file(dir + "/taken/keep"), "kept");
  EXPECT_EQ(entries(dir), 1u);
}

}  // namespace
}  // namespace guff::test
