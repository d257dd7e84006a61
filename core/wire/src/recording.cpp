// client/recording.h: the recording file format (writer, streaming reader, pose decoding).
#include "guff/wire/recording.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"

namespace guff::rec {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}
void put_i64(std::string& out, int64_t v) {
  const auto u = static_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xffu));
}
uint32_t get_u32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
int64_t get_i64(const unsigned char* p) {
  uint64_t u = 0;
  for (int i = 7; i >= 0; --i) u = (u << 8) | p[i];
  return static_cast<int64_t>(u);
}

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kServer: return "server address";
    case Kind::kServerInfo: return "ServerInfo";
    case Kind::kTypes: return "ListTypesReply";
    case Kind::kRequest: return "ClientReport";
    case Kind::kFrame: return "Frame";
  }
  return "?";
}

std::string errno_text() { return std::strerror(errno); }

}  // namespace

uint32_t crc32(const void* data, size_t n, uint32_t crc) {
  const auto& t = crc_table();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = t[(crc ^ p[i]) & 0xffu] ^ (crc >> 8);
  return ~crc;
}

// ---- Writer ----------------------------------------------------------------------------------------

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_);
}

bool Writer::open(const std::string& path, const Header& header) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    error_ = path + ": cannot create: " + errno_text();
    return false;
  }
  std::string pre(kMagic, sizeof kMagic);
  put_u32(pre, kVersion);
  put_u32(pre, 0);
  bytes_ = 0;
  if (!write_all(pre)) return false;
  std::string payload;
  if (header.server.size() > kMaxAddressBytes) {
    error_ = path_ + ": server address longer than " + std::to_string(kMaxAddressBytes) + " bytes";
    return false;
  }
  if (!write_record(Kind::kServer, header.started_unix_ns, header.server)) return false;
  if (!header.info.SerializeToString(&payload) || !write_record(Kind::kServerInfo, header.started_unix_ns, payload))
    return false;
  if (!header.types.SerializeToString(&payload) || !write_record(Kind::kTypes, header.started_unix_ns, payload))
    return false;
  if (!header.request.SerializeToString(&payload) || !write_record(Kind::kRequest, header.started_unix_ns, payload))
    return false;
  return true;
}

bool Writer::write_frame(const guff::v1::Frame& frame, int64_t received_unix_ns) {
  std::string payload;
  if (!frame.SerializeToString(&payload)) {
    error_ = path_ + ": cannot serialize frame " + std::to_string(frames_);
    return false;
  }
  if (!write_record(Kind::kFrame, received_unix_ns, payload)) return false;
  ++frames_;
  return true;
}

bool Writer::write_record(Kind kind, int64_t unix_ns, const std::string& payload) {
  if (fd_ < 0) {
    error_ = path_ + ": not open";
    return false;
  }
  if (payload.size() > kMaxRecordBytes) {
    error_ = path_ + ": a " + kind_name(kind) + " of " + std::to_string(payload.size()) + " bytes exceeds the " +
             std::to_string(kMaxRecordBytes) + "-byte record limit";
    return false;
  }
  buffer_.clear();
  put_u32(buffer_, static_cast<uint32_t>(kind));
  put_u32(buffer_, static_cast<uint32_t>(payload.size()));
  put_i64(buffer_, unix_ns);
  const uint32_t crc = crc32(payload.data(), payload.size(), crc32(buffer_.data(), buffer_.size()));
  put_u32(buffer_, crc);
  buffer_ += payload;
  return write_all(buffer_);
}

bool Writer::write_all(const std::string& bytes) {
  const char* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error_ = path_ + ": write failed at offset " + std::to_string(bytes_ + (bytes.size() - left)) + ": " +
               (n < 0 ? errno_text() : std::string("no progress"));
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  bytes_ += bytes.size();
  return true;
}

bool Writer::close() {
  if (fd_ < 0) return error_.empty();
  bool ok = true;
  if (::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) {
    error_ = path_ + ": fsync failed: " + errno_text();
    ok = false;
  }
  if (::close(fd_) != 0 && ok) {
    error_ = path_ + ": close failed: " + errno_text();
    ok = false;
  }
  fd_ = -1;
  return ok;
}

// ---- Reader ----------------------------------------------------------------------------------------

Reader::~Reader() {
  if (file_) std::fclose(file_);
}

bool Reader::fail(uint64_t at, const std::string& what) {
  error_ = path_ + ": offset " + std::to_string(at) + ": " + what;
  return false;
}

bool Reader::open(const std::string& path) {
  path_ = path;
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) {
    error_ = path + ": cannot open: " + errno_text();
    return false;
  }
  struct stat st {};
  if (::fstat(fileno(file_), &st) != 0 || !S_ISREG(st.st_mode)) {
    error_ = path + ": not a regular file";
    return false;
  }
  file_size_ = static_cast<uint64_t>(st.st_size);
  unsigned char pre[kPreambleBytes];
  const size_t got = std::fread(pre, 1, sizeof pre, file_);
  if (got < sizeof kMagic && std::memcmp(pre, kMagic, got) == 0)
    return fail(got, "truncated header: the file ends after " + std::to_string(got) +
                         " bytes, inside the 8-byte magic \"GUFFREC\\0\"");
  if (got < sizeof kMagic || std::memcmp(pre, kMagic, sizeof kMagic) != 0)
    return fail(0,
                "not a Guff recording (expected the 8-byte magic \"GUFFREC\\0\"" +
                    std::string(got < sizeof kMagic ? ", the file has only " + std::to_string(got) + " bytes)" : ")"));
  if (got < sizeof pre)
    return fail(got, "truncated header: the 16-byte preamble ends after " + std::to_string(got) + " bytes");
  const uint32_t version = get_u32(pre + 8), flags = get_u32(pre + 12);
  if (version != kVersion)
    return fail(8, "unsupported recording version " + std::to_string(version) + " (this guff reads version " +
                       std::to_string(kVersion) + ")");
  if (flags != 0) return fail(12, "unknown header flags " + std::to_string(flags) + " (expected 0)");
  offset_ = sizeof pre;
  const Kind order[] = {Kind::kServer, Kind::kServerInfo, Kind::kTypes, Kind::kRequest};
  uint64_t types_at = 0;
  for (const Kind want : order) {
    Kind kind{};
    int64_t ns = 0;
    uint64_t at = 0;
    const Next r = read_record(kind, ns, payload_, at);
    if (r == Next::kError) return false;
    if (r == Next::kEnd || r == Next::kTruncated)
      return fail(at, std::string("truncated header: expected the ") + kind_name(want) + " record, " +
                          (r == Next::kTruncated ? truncated_ : std::string("found the end of the file")));
    if (kind != want)
      return fail(at,
                  std::string("expected the ") + kind_name(want) + " record, found a " + kind_name(kind) + " record");
    if (kind == Kind::kTypes) types_at = at;
    bool parsed = true;
    switch (kind) {
      case Kind::kServer:
        if (payload_.size() > kMaxAddressBytes) return fail(at, "server address record longer than 4096 bytes");
        header_.server = payload_;
        header_.started_unix_ns = ns;
        break;
      case Kind::kServerInfo: parsed = header_.info.ParseFromString(payload_); break;
      case Kind::kTypes: parsed = header_.types.ParseFromString(payload_); break;
      case Kind::kRequest: parsed = header_.request.ParseFromString(payload_); break;
      case Kind::kFrame: break;
    }
    if (!parsed)
      return fail(at, std::string("the ") + kind_name(kind) + " record (" + std::to_string(payload_.size()) +
                          " bytes) is not a valid guff.v1." + kind_name(kind) + " message");
  }
  for (int t = 0; t < header_.types.types_size(); ++t) {
    const auto& type = header_.types.types(t);
    const auto joints = static_cast<size_t>(type.joint_names_size());
    if (static_cast<size_t>(type.parents_size()) != joints || static_cast<size_t>(type.bind_local_size()) != 7 * joints)
      return fail(types_at, "type " + std::to_string(t) + " (\"" + type.name() + "\") lists " + std::to_string(joints) +
                                " joints but " + std::to_string(type.parents_size()) + " parents and " +
                                std::to_string(type.bind_local_size()) + " bind floats (expected 7 per joint)");
  }
  return true;
}

Reader::Next Reader::read_record(Kind& kind, int64_t& unix_ns, std::string& payload, uint64_t& at) {
  at = offset_;
  unsigned char head[kRecordHeaderBytes];
  const size_t got = std::fread(head, 1, sizeof head, file_);
  if (got == 0 && std::feof(file_)) return Next::kEnd;
  if (got < sizeof head) {
    if (std::ferror(file_)) return fail(at, "read error: " + errno_text()), Next::kError;
    truncated_ = "the 20-byte record header ends after " + std::to_string(got) + " bytes";
    return Next::kTruncated;
  }
  const uint32_t k = get_u32(head), length = get_u32(head + 4), crc = get_u32(head + 16);
  unix_ns = get_i64(head + 8);
  if (k < static_cast<uint32_t>(Kind::kServer) || k > static_cast<uint32_t>(Kind::kFrame))
    return fail(at, "unknown record kind " + std::to_string(k) + " (expected 1..5)"), Next::kError;
  kind = static_cast<Kind>(k);
  if (length > kMaxRecordBytes)
    return fail(at + 4, std::string("record length ") + std::to_string(length) + " exceeds the " +
                            std::to_string(kMaxRecordBytes) + "-byte limit (" + kind_name(kind) + " record)"),
           Next::kError;
  const uint64_t body = at + sizeof head;
  if (body + length > file_size_) {  // never allocate for bytes the file does not have
    truncated_ = std::string("the ") + kind_name(kind) + " record declares " + std::to_string(length) +
                 " payload bytes, the file has " + std::to_string(file_size_ > body ? file_size_ - body : 0) + " left";
    return Next::kTruncated;
  }
  payload.resize(length);
  const size_t read = length ? std::fread(payload.data(), 1, length, file_) : 0;
  if (read < length) {
    if (std::ferror(file_)) return fail(body, "read error: " + errno_text()), Next::kError;
    truncated_ = std::string("the ") + kind_name(kind) + " record declares " + std::to_string(length) +
                 " payload bytes, the file has " + std::to_string(read) + " left";
    return Next::kTruncated;
  }
  const uint32_t actual = crc32(payload.data(), payload.size(), crc32(head, 16));
  if (actual != crc) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "CRC-32 mismatch (stored %08x, computed %08x)", crc, actual);
    return fail(at, std::string(kind_name(kind)) + " record of " + std::to_string(length) + " bytes: " + buf),
           Next::kError;
  }
  offset_ = body + length;
  return Next::kFrame;
}

Reader::Next Reader::next(FrameRecord& out) {
  if (!file_) {
    error_ = path_ + ": not open";
    return Next::kError;
  }
  Kind kind{};
  uint64_t at = 0;
  const Next r = read_record(kind, out.received_unix_ns, payload_, at);
  if (r == Next::kTruncated) {
    fail(at, "truncated record: " + truncated_ + " (after " + std::to_string(frames_) + " complete frames)");
    return r;
  }
  if (r != Next::kFrame) return r;
  if (kind != Kind::kFrame)
    return fail(at, std::string("expected a Frame record, found a ") + kind_name(kind) + " record"), Next::kError;
  if (!out.frame.ParseFromString(payload_))
    return fail(at, "Frame record " + std::to_string(frames_) + " (" + std::to_string(payload_.size()) +
                        " bytes) is not a valid guff.v1.Frame message"),
           Next::kError;
  std::string why;
  if (!check_indices(header_, out.frame, why))
    return fail(at, "frame " + std::to_string(frames_) + " (tick " + std::to_string(out.frame.tick()) + "): " + why),
           Next::kError;
  out.offset = at;
  out.size = offset_ - at;
  ++frames_;
  return Next::kFrame;
}

bool check_indices(const Header& header, const guff::v1::Frame& frame, std::string& why) {
  const auto& types = header.types.types();
  for (const auto& ch : frame.characters()) {
    const std::string who = "character " + std::to_string(ch.id());
    if (ch.type_index() >= static_cast<uint32_t>(types.size())) {
      why = who + " has type_index " + std::to_string(ch.type_index()) + " but the recording lists " +
            std::to_string(types.size()) + " types";
      return false;
    }
    const auto& type = types[static_cast<int>(ch.type_index())];
    if (ch.state_index() >= static_cast<uint32_t>(type.states_size())) {
      why = who + " has state_index " + std::to_string(ch.state_index()) + " but type \"" + type.name() + "\" has " +
            std::to_string(type.states_size()) + " states";
      return false;
    }
    if (ch.sequence_index() >= static_cast<uint32_t>(type.sequences_size())) {
      why = who + " has sequence_index " + std::to_string(ch.sequence_index()) + " but type \"" + type.name() +
            "\" has " + std::to_string(type.sequences_size()) + " sequences";
      return false;
    }
  }
  return true;
}

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

bool check_joints(const std::vector<Transform>& joints, std::string& why) {
  for (size_t j = 0; j < joints.size(); ++j) {
    const Quat& q = joints[j].rotation;
    const float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!finite(joints[j].translation) || !std::isfinite(n) || std::fabs(n - 1.0f) > 1e-3f) {
      why = "joint " + std::to_string(j) +
            " decodes to a non-finite value or a non-unit rotation (|q| = " + std::to_string(n) + ")";
      return false;
    }
  }
  return true;
}

}  // namespace

bool decode_pose(const guff::v1::CharacterTypeInfo& type, const guff::v1::CharacterFrame& ch, DecodedPose& out,
                 std::string& why) {
  out.format = ch.format();
  out.joints.clear();
  out.vertices.clear();
  const std::string& pose = ch.pose();
  const auto joints = static_cast<size_t>(type.joint_names_size());
  const std::string bytes = std::to_string(pose.size()) + "-byte ";
  switch (ch.format()) {
    case guff::v1::POSE_NONE:
      if (!pose.empty()) {
        why = bytes + "pose with format POSE_NONE";
        return false;
      }
      return true;
    case guff::v1::POSE_LOCAL_F32:
    case guff::v1::POSE_MODEL_F32:
      out.joints.resize(joints);
      if (!net::decode_joints_f32(pose, out.joints)) {
        why =
            bytes + "float32 joint pose does not hold the type's " + std::to_string(joints) + " joints (28 bytes each)";
        return false;
      }
      return check_joints(out.joints, why);
    case guff::v1::POSE_JOINTS_QUANTIZED:
    case guff::v1::POSE_JOINTS_QUANTIZED_DELTA: {
      if (type.bind_local_size() != static_cast<int>(7 * joints)) {
        why = "the type's bind pose has " + std::to_string(type.bind_local_size()) + " floats, expected 7 per joint";
        return false;
      }
      const bool delta_format = ch.format() == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
      if (!delta_format) {
        const int sent = net::joints_in_quantized(pose);
        if (sent != static_cast<int>(joints)) {
          why = bytes + "quantized pose holds " + std::to_string(sent) + " joints, the type has " +
                std::to_string(joints);
          return false;
        }
      }
      std::vector<Transform> bind(joints);
      const auto& b = type.bind_local();
      for (size_t j = 0; j < joints; ++j) {
        const auto at = static_cast<int>(7 * j);
        bind[j].translation = Vec3(b[at], b[at + 1], b[at + 2]);
        bind[j].rotation = Quat(b[at + 6], b[at + 3], b[at + 4], b[at + 5]);
      }
      out.joints.resize(joints);
      if (delta_format) {
        // A recording holds frames as the SDK resolved them: keys (guff/client/delta.h).
        const net::JointsDecode d = net::decode_joints_key(pose, bind, out.joints);
        if (d != net::JointsDecode::kOk) {
          why = bytes + "quantized delta record: " + net::to_string(d) +
                (d == net::JointsDecode::kNoBaseline ? " (a recording holds keys only)" : "");
          return false;
        }
      } else if (!net::decode_joints_quantized(pose, bind, out.joints)) {
        why = bytes + "quantized pose is malformed";
        return false;
      }
      return check_joints(out.joints, why);
    }
    case guff::v1::POSE_VERTICES_F32:
    case guff::v1::POSE_VERTICES_Q16: {
      const bool q16 = ch.format() == guff::v1::POSE_VERTICES_Q16;
      const int n = q16 ? net::vertices_in_q16(pose) : net::vertices_in_f32(pose);
      if (n < 0 || static_cast<uint32_t>(n) != type.num_vertices()) {
        why = bytes + (q16 ? "16-bit" : "float32") + " vertex pose holds " + std::to_string(n) +
              " vertices, the type has " + std::to_string(type.num_vertices());
        return false;
      }
      out.vertices.resize(static_cast<size_t>(n));
      if (!(q16 ? net::decode_vertices_q16(pose, out.vertices) : net::decode_vertices_f32(pose, out.vertices))) {
        why = bytes + "vertex pose is malformed";
        return false;
      }
      for (size_t v = 0; v < out.vertices.size(); ++v)
        if (!finite(out.vertices[v])) {
          why = "vertex " + std::to_string(v) + " is not finite";
          return false;
        }
      return true;
    }
    default: why = "unknown pose format " + std::to_string(static_cast<int>(ch.format())); return false;
  }
}

}  // namespace guff::rec
