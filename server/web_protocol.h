#pragma once
// The browser transport's envelopes (docs/viewer.md "The WebSocket protocol"): every WebSocket
// message is binary, one kind byte, then the kind's fields, little-endian, then (for most kinds) a
// guff.v1 protobuf message exactly as gRPC would carry it. Pure functions: any thread.
//
//   browser -> guffd
//     0x01 HELLO   token (printable ASCII, may be empty)          first message, exactly once
//     0x02 CALL    u32 call id, u8 n, n bytes method ("Command"), request message
//     0x03 REPORT  ClientReport                                    the first one opens the stream
//   guffd -> browser
//     0x82 REPLY       u32 call id, u32 status code, u16 n, n bytes message (UTF-8), reply message
//     0x83 FRAME       Frame
//     0x84 STREAM_END  u32 status code, message (UTF-8, the rest)

#include <cstdint>
#include <string>
#include <string_view>

namespace guff::server::web {

enum class Kind : uint8_t {
  kHello = 0x01,
  kCall = 0x02,
  kReport = 0x03,
  kReply = 0x82,
  kFrame = 0x83,
  kStreamEnd = 0x84,
};

inline constexpr size_t kMaxTokenBytes = 4096;
inline constexpr size_t kMaxMethodBytes = 64;

// One browser message, parsed; the views point into the message.
struct ClientMessage {
  Kind kind = Kind::kHello;
  std::string_view token;    // kHello
  uint32_t call_id = 0;      // kCall
  std::string_view method;   // kCall: a method name of guff.v1.Guff, letters only
  std::string_view payload;  // kCall: the request; kReport: the ClientReport
};

// Parses one message; false with `error` set (for the close reason) when it is malformed.
bool parse_client_message(std::string_view data, ClientMessage& out, std::string& error);

// The bytes before a reply's message (kind, id, code, status message cut to 1024 bytes).
std::string reply_header(uint32_t call_id, uint32_t code, std::string_view message);
// The byte before a frame.
inline constexpr char kFrameHeader = static_cast<char>(Kind::kFrame);
// A whole STREAM_END message.
std::string stream_end(uint32_t code, std::string_view message);

// Builders of browser messages (for tests and tools): HELLO, CALL, REPORT.
std::string hello(std::string_view token);
std::string call(uint32_t call_id, std::string_view method, std::string_view request);
std::string report(std::string_view client_report);

}  // namespace guff::server::web
