// libFuzzer entry point: a character configuration (guff.config.v1 JSON, core/authoring
// config/character.h: the strict JSON reader, the schema, validation, positions) on arbitrary
// bytes: never a crash, a hang or an out-of-bounds read; an error always has a message; a
// configuration that parses and validates is written (as `guff tune plan` writes it) as JSON
// that parses and validates to the same message.

#include <google/protobuf/util/message_differencer.h>

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "guff/config/character.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = guff::config::parse_character(text, "fuzz.character.json");
  if (!r.ok()) {
    if (r.error().message.empty()) __builtin_trap();
    return 0;
  }
  const std::string written = guff::config::character_to_json(*r);
  const auto again = guff::config::parse_character(written, "written.json");
  if (!again.ok() || !google::protobuf::util::MessageDifferencer::Equals(*again, *r)) __builtin_trap();
  return 0;
}
