#include "web_protocol.h"

namespace guff::server::web {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

uint32_t get_u32(std::string_view s, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

bool printable_ascii(std::string_view s) {
  for (char c : s)
    if (c < 0x20 || c > 0x7e) return false;
  return true;
}

bool letters(std::string_view s) {
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'))) return false;
  return !s.empty();
}

}  // namespace

bool parse_client_message(std::string_view data, ClientMessage& out, std::string& error) {
  if (data.empty()) {
    error = "empty message";
    return false;
  }
  out = ClientMessage{};
  const auto kind = static_cast<unsigned char>(data[0]);
  const std::string_view rest = data.substr(1);
  switch (kind) {
    case static_cast<unsigned char>(Kind::kHello):
      // The token becomes 'authorization: Bearer TOKEN' metadata: gRPC accepts printable ASCII.
      if (rest.size() > kMaxTokenBytes || !printable_ascii(rest)) {
        error = "the token must be at most 4096 printable ASCII characters";
        return false;
      }
      out.kind = Kind::kHello;
      out.token = rest;
      return true;
    case static_cast<unsigned char>(Kind::kCall): {
      if (rest.size() < 5) {
        error = "CALL shorter than its header";
        return false;
      }
      const size_t n = static_cast<unsigned char>(rest[4]);
      if (rest.size() < 5 + n || n > kMaxMethodBytes || !letters(rest.substr(5, n))) {
        error = "CALL without a method name (letters only)";
        return false;
      }
      out.kind = Kind::kCall;
      out.call_id = get_u32(rest, 0);
      out.method = rest.substr(5, n);
      out.payload = rest.substr(5 + n);
      return true;
    }
    case static_cast<unsigned char>(Kind::kReport):
      out.kind = Kind::kReport;
      out.payload = rest;
      return true;
    default: break;
  }
  error = "unknown message kind " + std::to_string(kind);
  return false;
}

std::string reply_header(uint32_t call_id, uint32_t code, std::string_view message) {
  message = message.substr(0, 1024);
  std::string out;
  out.reserve(11 + message.size());
  out.push_back(static_cast<char>(Kind::kReply));
  put_u32(out, call_id);
  put_u32(out, code);
  out.push_back(static_cast<char>(message.size() & 0xffu));
  out.push_back(static_cast<char>(message.size() >> 8));
  out.append(message);
  return out;
}

std::string stream_end(uint32_t code, std::string_view message) {
  std::string out(1, static_cast<char>(Kind::kStreamEnd));
  put_u32(out, code);
  out.append(message.substr(0, 1024));
  return out;
}

std::string hello(std::string_view token) {
  return std::string(1, static_cast<char>(Kind::kHello)) + std::string(token);
}

std::string call(uint32_t call_id, std::string_view method, std::string_view request) {
  std::string out(1, static_cast<char>(Kind::kCall));
  put_u32(out, call_id);
  out.push_back(static_cast<char>(method.size()));
  out.append(method);
  out.append(request);
  return out;
}

std::string report(std::string_view client_report) {
  return std::string(1, static_cast<char>(Kind::kReport)) + std::string(client_report);
}

}  // namespace guff::server::web
