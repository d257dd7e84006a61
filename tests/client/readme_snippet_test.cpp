// README.md's SDK snippet ("Using Guff as a library") is the code tests/consumer/main.cpp compiles
// against the installed SDK (ctest sdk_consumer), line for line: the README cannot show an API
// that does not build.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::string> lines_between(const std::string& text, const std::string& begin, const std::string& end) {
  std::vector<std::string> out;
  const size_t a = text.find(begin);
  if (a == std::string::npos) return out;
  const size_t from = text.find('\n', a) + 1;
  const size_t b = text.find(end, from);
  if (b == std::string::npos) return out;
  size_t at = from;
  while (at < b) {
    size_t eol = text.find('\n', at);
    std::string line = text.substr(at, eol - at);
    at = eol + 1;
    if (line.find(end) != std::string::npos) break;
    line.erase(0, line.find_first_not_of(' '));  // the consumer indents by two
    out.push_back(line);
  }
  return out;
}

TEST(Readme, SdkSnippetIsTheCodeTheConsumerCompiles) {
  const std::string root = GUFF_SOURCE_DIR;
  const auto readme = lines_between(read(root + "/README.md"), "```cpp\nnamespace gc = guff::client;", "```");
  const auto consumer =
      lines_between(read(root + "/tests/consumer/main.cpp"), "// README snippet begins", "// README snippet ends");
  ASSERT_GE(consumer.size(), 10u) << "the snippet markers are missing from tests/consumer/main.cpp";
  EXPECT_EQ(readme, consumer);
}

}  // namespace
