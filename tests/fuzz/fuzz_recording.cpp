// libFuzzer entry point: the recording reader (core/wire recording.h: preamble, header records,
// frame records with CRCs, every pose decoded against its type) on arbitrary bytes, as
// `guff replay` reads a file: never a crash, a hang or an out-of-bounds read; every failure has
// a message. The bytes are given to the reader as a file (an in-memory one: memfd).

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "guff/wire/recording.h"

namespace {

int memory_file() {
  static const int fd = memfd_create("fuzz.guffrec", 0);
  return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memory_file();
  if (fd < 0 || ftruncate(fd, 0) != 0) __builtin_trap();
  for (std::size_t at = 0; at < size;) {
    const ssize_t n = pwrite(fd, data + at, size - at, static_cast<off_t>(at));
    if (n <= 0) __builtin_trap();
    at += static_cast<std::size_t>(n);
  }
  guff::rec::Reader reader;
  if (!reader.open("/proc/self/fd/" + std::to_string(fd))) {
    if (reader.error().empty()) __builtin_trap();
    return 0;
  }
  const guff::rec::Header& header = reader.header();
  guff::rec::FrameRecord record;
  guff::rec::DecodedPose pose;
  std::string why;
  for (int frames = 0; frames < 10000; ++frames) {
    const auto next = reader.next(record);
    if (next != guff::rec::Reader::Next::kFrame) {
      if (next != guff::rec::Reader::Next::kEnd && reader.error().empty()) __builtin_trap();
      break;
    }
    // What guff replay does with every frame: its indices, then each pose against its type.
    if (!guff::rec::check_indices(header, record.frame, why)) continue;
    for (const auto& ch : record.frame.characters()) {
      const auto& type = header.types.types(static_cast<int>(ch.type_index()));
      if (!guff::rec::decode_pose(type, ch, pose, why) && why.empty()) __builtin_trap();
    }
  }
  return 0;
}
