#pragma once
// A blocking browser stand-in for the end-to-end tests of guffd's HTTP server and WebSocket
// (server/http_server.h, web_protocol.h): HTTP GETs and one WebSocket, plain or TLS, on Boost.Beast.
// Every read has a socket timeout (a hang guard; a timeout fails the test).

#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>

#include "guff/v1/guff.pb.h"
#include "web_protocol.h"

namespace guff::test {

namespace web = guff::server::web;
namespace web_net {
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
}  // namespace web_net

inline void set_read_timeout(int fd, double seconds) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(seconds);
  tv.tv_usec = static_cast<suseconds_t>((seconds - static_cast<double>(tv.tv_sec)) * 1e6);
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

struct HttpReply {
  int status = 0;  // 0: no answer
  std::string body;
  std::string content_type;
};

// One request on a fresh plain connection; `upgrade_origin` set: a WebSocket upgrade request
// from that Origin ("" for none) instead, whose refusal is an HTTP reply.
inline HttpReply http_request(int port, const std::string& target, web_net::http::verb verb = web_net::http::verb::get,
                              const std::optional<std::string>& upgrade_origin = std::nullopt) {
  using namespace web_net;
  HttpReply out;
  asio::io_context io;
  tcp::socket socket(io);
  beast::error_code ec;
  socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port)), ec);
  if (ec) return out;
  set_read_timeout(socket.native_handle(), 10.0);
  http::request<http::empty_body> req(verb, target, 11);
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (upgrade_origin) {
    req.set(http::field::connection, "Upgrade");
    req.set(http::field::upgrade, "websocket");
    req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    req.set(http::field::sec_websocket_version, "13");
    if (!upgrade_origin->empty()) req.set(http::field::origin, *upgrade_origin);
  }
  http::write(socket, req, ec);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.skip(verb == http::verb::head);  // a HEAD reply has a Content-Length and no body
  http::read(socket, buffer, parser, ec);
  if (ec) return out;
  const auto& res = parser.get();
  out.status = static_cast<int>(res.result_int());
  out.body = res.body();
  out.content_type = std::string(res[http::field::content_type]);
  return out;
}

inline HttpReply upgrade_request(int port, const std::string& target, const std::string& origin) {
  return http_request(port, target, web_net::http::verb::get, origin);
}

// What guffd sends a browser, parsed (web_protocol.h).
struct WebMessage {
  web::Kind kind = web::Kind::kFrame;
  uint32_t call_id = 0, code = 0;
  std::string message;  // status message (REPLY, STREAM_END)
  std::string payload;  // the reply or Frame bytes
};

inline bool parse_server_message(const std::string& data, WebMessage& out) {
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(data[at + i])) << (8 * i);
    return v;
  };
  if (data.empty()) return false;
  out = WebMessage{};
  out.kind = static_cast<web::Kind>(static_cast<unsigned char>(data[0]));
  switch (out.kind) {
    case web::Kind::kReply: {
      if (data.size() < 11) return false;
      out.call_id = u32(1);
      out.code = u32(5);
      const size_t n =
          static_cast<unsigned char>(data[9]) | (static_cast<size_t>(static_cast<unsigned char>(data[10])) << 8);
      if (data.size() < 11 + n) return false;
      out.message = data.substr(11, n);
      out.payload = data.substr(11 + n);
      return true;
    }
    case web::Kind::kFrame: out.payload = data.substr(1); return true;
    case web::Kind::kStreamEnd:
      if (data.size() < 5) return false;
      out.code = u32(1);
      out.message = data.substr(5);
      return true;
    default: return false;
  }
}

// One WebSocket to guffd's /guff; Next is a tcp::socket or an ssl_stream over one.
template <class Next>
class BasicWebClient {
 public:
  using Socket = web_net::websocket::stream<Next>;
  static constexpr bool kTls = !std::is_same_v<Next, web_net::tcp::socket>;

  BasicWebClient() requires(!kTls) : ws_(io_) {}
  explicit BasicWebClient(boost::asio::ssl::context& tls) requires(kTls) : ws_(io_, tls) {}

  // Connects and upgrades; the handshake's error ("" when it worked). `origin`: the Origin header
  // (a browser sends its page's), empty for none.
  std::string connect(int port, const std::string& origin = "", const std::string& path = "/guff",
                      const std::string& host = "127.0.0.1") {
    using namespace web_net;
    beast::error_code ec;
    auto& socket = beast::get_lowest_layer(ws_);
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port)), ec);
    if (ec) return "connect: " + ec.message();
    set_read_timeout(socket.native_handle(), 30.0);
    if constexpr (kTls) {
      ws_.next_layer().handshake(asio::ssl::stream_base::client, ec);
      if (ec) return "tls: " + ec.message();
    }
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    websocket::response_type res;
    ws_.handshake(res, host + ":" + std::to_string(port), path, ec);
    status_ = static_cast<int>(res.result_int());
    if (ec) return "handshake: " + ec.message();
    ws_.binary(true);
    ws_.read_message_max(256u << 20);
    return {};
  }
  int handshake_status() const { return status_; }  // 101 when upgraded

  bool send(const std::string& bytes) {
    boost::beast::error_code ec;
    ws_.write(boost::asio::buffer(bytes), ec);
    return !ec;
  }
  bool send_text(const std::string& text) {
    boost::beast::error_code ec;
    ws_.text(true);
    ws_.write(boost::asio::buffer(text), ec);
    ws_.binary(true);
    return !ec;
  }
  // The next message; nullopt when the socket closed or failed (close_code() says how).
  std::optional<WebMessage> read() {
    boost::beast::flat_buffer buffer;
    boost::beast::error_code ec;
    ws_.read(buffer, ec);
    if (ec) return std::nullopt;
    WebMessage m;
    if (!parse_server_message(boost::beast::buffers_to_string(buffer.data()), m)) return std::nullopt;
    return m;
  }
  // The next message of `kind`, skipping frames (and other kinds) before it.
  std::optional<WebMessage> read_kind(web::Kind kind) {
    for (;;) {
      auto m = read();
      if (!m || m->kind == kind) return m;
    }
  }
  // The next Frame.
  bool read_frame(guff::v1::Frame& frame) {
    auto m = read_kind(web::Kind::kFrame);
    return m && frame.ParseFromString(m->payload);
  }
  // A unary call, waiting for its reply (frames before it are skipped).
  WebMessage call(uint32_t id, const std::string& method, const google::protobuf::Message& request) {
    send(web::call(id, method, request.SerializeAsString()));
    for (;;) {
      auto m = read_kind(web::Kind::kReply);
      if (!m) return WebMessage{web::Kind::kStreamEnd, 0, 9999, "closed", {}};
      if (m->call_id == id) return *m;
    }
  }
  uint16_t close_code() const { return static_cast<uint16_t>(ws_.reason().code); }
  std::string close_reason() const { return std::string(ws_.reason().reason.c_str()); }
  void close() {
    boost::beast::error_code ec;
    ws_.close(web_net::websocket::close_code::normal, ec);
  }

 private:
  boost::asio::io_context io_;
  Socket ws_;
  int status_ = 0;
};

using WebClient = BasicWebClient<web_net::tcp::socket>;
using TlsWebClient = BasicWebClient<boost::beast::ssl_stream<web_net::tcp::socket>>;

inline std::string report_bytes(double fps, guff::v1::PoseFormat format) {
  guff::v1::ClientReport r;
  r.set_fps(fps);
  r.set_format(format);
  return web::report(r.SerializeAsString());
}

}  // namespace guff::test
