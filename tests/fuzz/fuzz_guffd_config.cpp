// libFuzzer entry point: guffd's config file (server/guffd_config.h, on guff/base/json_reader.h)
// on arbitrary bytes: never a crash, a hang or an out-of-bounds read; an error always has a
// message and a place; a configuration that parses prints (--print-config) as text that parses
// back to the same configuration.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "guffd_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = guff::server::parse_guffd_config(text, "fuzz.json", "/base");
  if (!r.ok()) {
    if (r.error().message.empty() || r.error().file != "fuzz.json") __builtin_trap();
    return 0;
  }
  const std::string printed = guff::server::guffd_config_json(*r);
  const auto again = guff::server::parse_guffd_config(printed, "printed.json", "/base");
  if (!again.ok() || !(*again == *r)) __builtin_trap();
  (void)guff::server::check_guffd_config(*r, "fuzz.json");
  return 0;
}
