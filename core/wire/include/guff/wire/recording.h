#pragma once
// Guff recordings (`guff record -o FILE`, read back by `guff replay FILE`): a self-describing file
// of the frames one Stream received. The layout is documented in docs/network.md ("Recordings").
//
//   preamble  8 bytes magic "GUFFREC\0", u32 version (1), u32 flags (0)
//   records   u32 kind, u32 payload length, i64 unix ns (client wall clock), u32 CRC-32, payload
//             kinds in order: server address, ServerInfo, ListTypesReply, ClientReport, then Frames
//
// Integers are little-endian. Each record is written with one write(2) before the next, so a
// recording cut short (crash, kill, full disk) is a complete prefix plus at most one partial record;
// the reader keeps every complete frame and reports the partial tail as "truncated".

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "guff/base/math.h"
#include "guff/v1/guff.pb.h"

namespace guff::rec {

inline constexpr char kMagic[8] = {'G', 'U', 'F', 'F', 'R', 'E', 'C', '\0'};
inline constexpr uint32_t kVersion = 1;
inline constexpr size_t kPreambleBytes = 16;
inline constexpr size_t kRecordHeaderBytes = 20;
// The largest payload a reader accepts (a Frame of 10,000 skinned soldiers is far below it).
inline constexpr uint32_t kMaxRecordBytes = 64u << 20;
// The largest server-address record (the first one).
inline constexpr uint32_t kMaxAddressBytes = 4096;

enum class Kind : uint32_t { kServer = 1, kServerInfo = 2, kTypes = 3, kRequest = 4, kFrame = 5 };

// Everything before the first frame: enough to decode the poses without a server.
struct Header {
  std::string server;           // HOST:PORT the recording was made from
  int64_t started_unix_ns = 0;  // wall clock of the client when the header was written
  guff::v1::ServerInfo info;
  guff::v1::ListTypesReply types;
  guff::v1::ClientReport request;  // the report sent to open the stream (fps, interest, format)
};

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of `n` bytes, continuing from `crc`.
uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

// Writes a recording. Every record goes out in one write(2) (retried on partial writes/EINTR).
class Writer {
 public:
  Writer() = default;
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Creates (or truncates) `path` and writes the preamble and the header records.
  bool open(const std::string& path, const Header& header);
  bool write_frame(const guff::v1::Frame& frame, int64_t received_unix_ns);
  // Flushes to the device (fsync) and closes; false when either fails.
  bool close();

  uint64_t bytes() const { return bytes_; }
  uint64_t frames() const { return frames_; }
  const std::string& error() const { return error_; }

 private:
  bool write_record(Kind kind, int64_t unix_ns, const std::string& payload);
  // Writes all of `bytes` at offset bytes_ (retrying short writes and EINTR), then advances bytes_.
  bool write_all(const std::string& bytes);

  int fd_ = -1;
  std::string path_;
  std::string buffer_;
  uint64_t bytes_ = 0;
  uint64_t frames_ = 0;
  std::string error_;
};

struct FrameRecord {
  guff::v1::Frame frame;
  int64_t received_unix_ns = 0;  // when the recording client received it
  uint64_t offset = 0;           // byte offset of the record in the file
  uint64_t size = 0;             // record bytes (header + payload)
};

// Reads a recording front to back without holding it in memory. Every message names the file and
// the byte offset and says what was expected.
class Reader {
 public:
  enum class Next { kFrame, kEnd, kTruncated, kError };

  Reader() = default;
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Opens `path` and reads the preamble and header; false (error()) when any of it is missing or bad.
  bool open(const std::string& path);
  const Header& header() const { return header_; }
  uint64_t file_size() const { return file_size_; }
  // The next frame. kEnd at a clean end of file; kTruncated when the file ends inside a record
  // (error() says where; the frames before it are complete); kError for a malformed record.
  Next next(FrameRecord& out);
  const std::string& error() const { return error_; }
  uint64_t offset() const { return offset_; }

 private:
  // Reads one record (header + payload); same results as next() with kFrame meaning "got one".
  Next read_record(Kind& kind, int64_t& unix_ns, std::string& payload, uint64_t& at);
  bool fail(uint64_t at, const std::string& what);

  std::FILE* file_ = nullptr;
  std::string path_;
  uint64_t file_size_ = 0;
  uint64_t offset_ = 0;
  uint64_t frames_ = 0;
  Header header_;
  std::string payload_;
  std::string error_;
  std::string truncated_;  // what a kTruncated read_record found (no file or offset)
};

// Checks a frame against the header's types: every type, state and sequence index is in range.
// False with a message (no file or offset) otherwise.
bool check_indices(const Header& header, const guff::v1::Frame& frame, std::string& why);

// A character's decoded pose: joints (parent-relative for local/quantized, model space for model)
// or skinned vertices, depending on the frame's format.
struct DecodedPose {
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;
  std::vector<Transform> joints;
  std::vector<Vec3> vertices;
};

// Decodes `ch.pose` with server/wire.h's decoders against its type (joint count, bind pose, vertex
// count); false with a reason when the payload does not match or a rotation is not a unit
// quaternion (|q| off by more than 1e-3) or a value is not finite.
bool decode_pose(const guff::v1::CharacterTypeInfo& type, const guff::v1::CharacterFrame& ch, DecodedPose& out,
                 std::string& why);

}  // namespace guff::rec
