#include "http_server.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <filesystem>
#include <future>
#include <optional>
#include <thread>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include "rpc_validation.h"
#include "server_limits.h"
#include "web_stream.h"

namespace guff::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

namespace {

using PlainStream = beast::tcp_stream;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;
template <class Stream>
constexpr bool kTls = std::is_same_v<Stream, TlsStream>;

// Boost 1.74's Beast speaks boost::string_view.
std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }
beast::string_view bsv(std::string_view s) { return {s.data(), s.size()}; }

constexpr auto kHttpTimeout = std::chrono::seconds(30);
constexpr std::string_view kWebSocketPath = "/guff";

// A live socket, for stop(). io thread.
class Connection {
 public:
  virtual ~Connection() = default;
  virtual void shut() = 0;  // closes the socket now
};

std::string_view content_type(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".ico") return "image/x-icon";
  return "application/octet-stream";
}

// The file a request target names under the web root, or "" when it names none (only plain
// relative paths of [A-Za-z0-9._-/] without "..": nothing outside the root, nothing to decode).
std::string file_for(std::string_view target, const std::string& root) {
  target = target.substr(0, target.find('?'));
  if (root.empty() || target.empty() || target[0] != '/') return {};
  if (target == "/") target = "/index.html";
  for (char c : target)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == '/')) return {};
  if (target.find("..") != std::string_view::npos || target.find("//") != std::string_view::npos) return {};
  std::error_code ec;
  const std::filesystem::path path = std::filesystem::path(root) / std::string(target.substr(1));
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  return path.string();
}

const char* kNoViewerPage = R"(<!doctype html><meta charset="utf-8"><title>guffd</title>
<h1>guffd serves no viewer</h1>
<p>The browser viewer was not built (node and npm were missing when Guff was built, see docs/viewer.md), or
guffd cannot find its files next to it (share/guff/web). The WebSocket at /guff works all the same.</p>
)";

}  // namespace

struct HttpServer::Impl {
  Impl(HttpOptions o, std::shared_ptr<grpc::Channel> channel, Log& l)
      : options(std::move(o)), log(l), gateway(std::move(channel), io, l) {}

  HttpOptions options;
  Log& log;
  // Declared before the io_context: handlers it still holds at destruction end sessions, which
  // forget themselves here.
  std::unordered_map<uint64_t, std::weak_ptr<Connection>> connections;
  uint64_t next_id = 0;
  asio::io_context io;
  WebGateway gateway;
  tcp::acceptor acceptor{io};
  asio::steady_timer retry{io};
  std::optional<ssl::context> tls;
  std::thread thread;
  int port = 0;

  bool secure() const { return tls.has_value(); }
  void accept();
  void on_socket(tcp::socket socket);
  uint64_t remember(const std::shared_ptr<Connection>& c) {
    connections[++next_id] = c;
    return next_id;
  }
  void forget(uint64_t id) { connections.erase(id); }
};

namespace {

// ---- a WebSocket -------------------------------------------------------------------------------
template <class Stream>
class WebSocketSession final : public Connection,
                               public WebOutput,
                               public std::enable_shared_from_this<WebSocketSession<Stream>> {
 public:
  WebSocketSession(HttpServer::Impl& server, Stream stream, std::string peer)
      : server_(server), ws_(std::move(stream)), peer_name_(std::move(peer)) {}
  ~WebSocketSession() override {
    if (peer_) peer_->closed();
    server_.forget(id_);
  }

  void run(http::request<http::string_body> req) {
    id_ = server_.remember(this->shared_from_this());
    beast::get_lowest_layer(ws_).expires_never();  // the WebSocket has timeouts of its own
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "guffd"); }));
    ws_.read_message_max(static_cast<size_t>(limits::kMaxRequestBytes));
    ws_.binary(true);
    ws_.async_accept(req, [self = this->shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  void shut() override {
    end("guffd is shutting down");
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

  // WebOutput
  void send(std::string header, grpc::ByteBuffer payload, bool frame) override {
    if (closing_ || ended_) return;
    queue_.push_back(Out{std::move(header), std::move(payload), frame, {}, {}});
    if (!writing_) write_next();
  }
  void close(std::string reason) override {
    if (closing_ || ended_) return;
    closing_ = true;
    reason_ = std::move(reason);
    if (writing_) {
      queue_.erase(queue_.begin() + 1, queue_.end());
      return;  // on_write closes
    }
    queue_.clear();
    start_close();
  }

 private:
  struct Out {
    std::string header;
    grpc::ByteBuffer payload;
    bool frame;
    std::vector<grpc::Slice> slices;
    std::vector<asio::const_buffer> buffers;
  };

  void on_accept(beast::error_code ec) {
    if (ec) return end("handshake: " + ec.message());
    server_.log.write(LogCategory::kStreamStart, spdlog::level::info,
                      "web {} open: peer={} (its calls and its stream go to the service in-process)", id_, peer_name_);
    peer_ = std::make_shared<WebPeer>(server_.gateway, this, id_);
    read();
  }

  void read() {
    ws_.async_read(in_, [self = this->shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) return end(ec == websocket::error::closed ? "closed by the browser" : ec.message());
    if (ended_) return;
    if (!ws_.got_binary()) {
      close("text messages are not part of the protocol (binary only)");
    } else if (!closing_) {
      const auto data = in_.cdata();
      peer_->on_message(std::string_view(static_cast<const char*>(data.data()), data.size()));
    }
    in_.consume(in_.size());
    read();  // until the close completes (or the socket fails)
  }

  void write_next() {
    Out& o = queue_.front();
    o.slices.clear();
    o.buffers.clear();
    if (o.payload.Length() > 0 && !o.payload.Dump(&o.slices).ok()) o.slices.clear();
    o.buffers.emplace_back(o.header.data(), o.header.size());
    for (const grpc::Slice& s : o.slices) o.buffers.emplace_back(s.begin(), s.size());
    writing_ = true;
    ws_.async_write(o.buffers, [self = this->shared_from_this()](beast::error_code ec, size_t) { self->on_write(ec); });
  }

  void on_write(beast::error_code ec) {
    writing_ = false;
    const bool frame = queue_.front().frame;
    queue_.pop_front();  // the message just written (end() keeps it while its write runs)
    if (ec || ended_) {
      queue_.clear();
      return end(ec ? ec.message() : "ended");
    }
    if (frame) ++frames_;
    if (closing_) {
      queue_.clear();
      return start_close();
    }
    if (frame && peer_) peer_->frame_written();  // may send the next frame
    if (!writing_ && !queue_.empty()) write_next();
  }

  void start_close() {
    std::string reason = reason_.substr(0, 120);  // a close frame's reason is at most 123 bytes
    ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, reason),
                    [self = this->shared_from_this()](beast::error_code) { self->end(self->reason_); });
  }

  void end(const std::string& why) {
    if (ended_) return;
    ended_ = true;
    if (peer_) peer_->closed();
    // The message being written stays until its write completes (the write reads its bytes).
    queue_.erase(writing_ ? queue_.begin() + 1 : queue_.begin(), queue_.end());
    server_.log.write(LogCategory::kStreamEnd, spdlog::level::info, "web {} end: {} (frames={})", id_, printable(why),
                      frames_);
  }

  HttpServer::Impl& server_;
  websocket::stream<Stream> ws_;
  const std::string peer_name_;
  uint64_t id_ = 0;
  beast::flat_buffer in_;
  std::shared_ptr<WebPeer> peer_;
  std::deque<Out> queue_;
  bool writing_ = false, closing_ = false, ended_ = false;
  std::string reason_;
  uint64_t frames_ = 0;
};

// ---- an HTTP connection: files, or the upgrade to the WebSocket -------------------------------
template <class Stream>
class HttpSession final : public Connection, public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(HttpServer::Impl& server, Stream stream, std::string peer)
      : server_(server), stream_(std::move(stream)), peer_name_(std::move(peer)) {}
  ~HttpSession() override { server_.forget(id_); }

  void run() {
    id_ = server_.remember(this->shared_from_this());
    beast::get_lowest_layer(stream_).expires_after(kHttpTimeout);
    if constexpr (kTls<Stream>) {
      stream_.async_handshake(ssl::stream_base::server, [self = this->shared_from_this()](beast::error_code ec) {
        if (!ec) self->read();
      });
    } else {
      read();
    }
  }

  void shut() override {
    beast::error_code ec;
    beast::get_lowest_layer(stream_).socket().close(ec);
  }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(static_cast<uint32_t>(kMaxHttpRequestBytes));
    parser_->body_limit(kMaxHttpRequestBytes);
    beast::get_lowest_layer(stream_).expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) return;  // the browser went, the request was too large or too slow: drop the connection
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));
    const bool head = req.method() == http::verb::head;
    if (req.method() != http::verb::get && !head) return text(req, http::status::method_not_allowed, "GET only\n");
    const std::string_view target = sv(req.target());
    if (target.substr(0, target.find('?')) == kWebSocketPath)
      return text(req, http::status::upgrade_required, "the WebSocket of guff.v1 messages (docs/viewer.md)\n");
    const std::string file = file_for(target, server_.options.web_root);
    if (file.empty()) {
      const bool root = target == "/" || target.substr(0, 2) == "/?";
      return text(req, http::status::not_found, root ? kNoViewerPage : "not found\n",
                  root ? "text/html; charset=utf-8" : "text/plain; charset=utf-8");
    }
    http::file_body::value_type body;
    body.open(file.c_str(), beast::file_mode::scan, ec);
    if (ec) return text(req, http::status::not_found, "not found\n");
    const uint64_t size = body.size();
    auto res =
        std::make_shared<http::response<http::file_body>>(std::piecewise_construct, std::make_tuple(std::move(body)),
                                                          std::make_tuple(http::status::ok, req.version()));
    headers(*res, content_type(file));
    res->content_length(size);
    res->keep_alive(req.keep_alive());
    if (head) {
      // The same headers without the body.
      auto empty = std::make_shared<http::response<http::empty_body>>(http::status::ok, req.version());
      headers(*empty, content_type(file));
      empty->content_length(size);
      empty->keep_alive(req.keep_alive());
      return write(std::move(empty));
    }
    write(std::move(res));
  }

  template <class Response>
  void headers(Response& res, std::string_view type) {
    res.set(http::field::server, "guffd");
    res.set(http::field::content_type, bsv(type));
    res.set(http::field::cache_control, "no-cache");  // the files change with each build
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Content-Security-Policy",
            "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; connect-src 'self'");
  }

  void text(const http::request<http::string_body>& req, http::status status, std::string_view body,
            std::string_view type = "text/plain; charset=utf-8") {
    auto res = std::make_shared<http::response<http::string_body>>(status, req.version());
    headers(*res, type);
    res->keep_alive(req.keep_alive());
    if (req.method() != http::verb::head) res->body() = std::string(body);
    res->prepare_payload();
    write(std::move(res));
  }

  template <class Response>
  void write(std::shared_ptr<Response> res) {
    const bool keep = res->keep_alive();
    http::async_write(stream_, *res, [self = this->shared_from_this(), res, keep](beast::error_code ec, size_t) {
      if (!ec && keep) self->read();
    });
  }

  void upgrade(http::request<http::string_body> req) {
    const std::string_view target = sv(req.target());
    std::string refusal;
    if (target.substr(0, target.find('?')) != kWebSocketPath) {
      refusal = "no WebSocket at this path (it is at /guff)";
    } else if (const std::string_view origin = sv(req[http::field::origin]); !origin.empty()) {
      // A page of another site must not drive guffd through the browser of someone who can
      // reach it (the token is the page's own, but a server without tokens trusts its network).
      const std::string expected =
          std::string(kTls<Stream> ? "https://" : "http://") + std::string(sv(req[http::field::host]));
      if (origin != expected) refusal = "cross-origin WebSocket refused (Origin " + std::string(origin) + ")";
    }
    if (!refusal.empty()) {
      server_.log.write(LogCategory::kRejected, spdlog::level::warn, "rejected WebSocket from {}: {}", peer_name_,
                        printable(refusal));
      return text(req, http::status::forbidden, refusal + "\n");
    }
    std::make_shared<WebSocketSession<Stream>>(server_, std::move(stream_), peer_name_)->run(std::move(req));
  }

  HttpServer::Impl& server_;
  Stream stream_;
  const std::string peer_name_;
  uint64_t id_ = 0;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void HttpServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
    if (ec) {  // out of descriptors, say: try again shortly rather than spin
      log.write(LogCategory::kRejected, spdlog::level::warn, "web accept: {}", ec.message());
      retry.expires_after(std::chrono::milliseconds(100));
      retry.async_wait([this](beast::error_code e) {
        if (!e) accept();
      });
      return;
    }
    on_socket(std::move(socket));
    accept();
  });
}

void HttpServer::Impl::on_socket(tcp::socket socket) {
  beast::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  const std::string peer = ec ? "?" : remote.address().to_string() + ":" + std::to_string(remote.port());
  if (connections.size() >= static_cast<size_t>(kMaxWebConnections)) {
    log.write(LogCategory::kRejected, spdlog::level::warn, "rejected connection from {}: {} connections open", peer,
              connections.size());
    socket.close(ec);
    return;
  }
  if (tls) {
    std::make_shared<HttpSession<TlsStream>>(*this, TlsStream(std::move(socket), *tls), peer)->run();
  } else {
    std::make_shared<HttpSession<PlainStream>>(*this, PlainStream(std::move(socket)), peer)->run();
  }
}

std::string default_web_root() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path root = (exe.parent_path() / ".." / "share" / "guff" / "web").lexically_normal();
  return std::filesystem::is_regular_file(root / "index.html", ec) ? root.string() : std::string();
}

HttpServer::HttpServer(HttpOptions options, std::shared_ptr<grpc::Channel> channel, Log& log)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(channel), log)) {}

HttpServer::~HttpServer() { stop(); }

Result<int> HttpServer::start() {
  Impl& m = *impl_;
  const HttpOptions& o = m.options;
  const std::string where = o.host + ":" + std::to_string(o.port);
  if (!o.tls_cert.empty()) {
    try {
      m.tls.emplace(ssl::context::tls_server);
      m.tls->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                         ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1);
      m.tls->use_certificate_chain_file(o.tls_cert);
      m.tls->use_private_key_file(o.tls_key, ssl::context::pem);
    } catch (const boost::system::system_error& e) {
      return Error{o.tls_cert, 0, 0, std::string("the viewer's TLS: ") + e.what()};
    }
  }
  beast::error_code ec;
  tcp::resolver resolver(m.io);
  const auto found = resolver.resolve(o.host, "0", ec);
  if (ec || found.empty()) return Error{"", 0, 0, "--http: cannot resolve '" + o.host + "': " + ec.message()};
  tcp::endpoint endpoint = found.begin()->endpoint();
  auto bind = [&](uint16_t port) {
    endpoint.port(port);
    beast::error_code e;
    if (m.acceptor.is_open()) m.acceptor.close(e);
    m.acceptor.open(endpoint.protocol(), e);
    if (!e) m.acceptor.set_option(asio::socket_base::reuse_address(true), e);
    if (!e) m.acceptor.bind(endpoint, e);
    if (!e) m.acceptor.listen(asio::socket_base::max_listen_connections, e);
    return e;
  };
  ec = bind(static_cast<uint16_t>(o.port));
  if (ec && o.fall_back_to_any && o.port != 0) {
    m.log.write(LogCategory::kServer, spdlog::level::warn, "viewer: {} is taken ({}), serving on a free port instead",
                where, ec.message());
    ec = bind(0);
  }
  if (ec) return Error{"", 0, 0, "--http: cannot listen on " + where + ": " + ec.message()};
  m.port = m.acceptor.local_endpoint().port();
  m.log.write(LogCategory::kServer, spdlog::level::info, "viewer: serving {} (files from {})", url(),
              o.web_root.empty() ? std::string("nowhere: the viewer was not built") : o.web_root);
  m.accept();
  m.thread = std::thread([&m] {
    auto guard = asio::make_work_guard(m.io);
    m.io.run();
  });
  return m.port;
}

void HttpServer::stop() {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  std::promise<void> shut;
  asio::post(m.io, [&m, &shut] {
    beast::error_code ec;
    m.acceptor.close(ec);
    m.retry.cancel();
    std::vector<std::shared_ptr<Connection>> open;
    for (const auto& [id, weak] : m.connections)
      if (auto c = weak.lock()) open.push_back(std::move(c));
    for (const auto& c : open) c->shut();
    shut.set_value();
  });
  shut.get_future().wait();
  // The browsers' calls are gRPC calls of this server, now cancelled: they end promptly.
  if (!m.gateway.wait_idle(10.0))
    m.log.write(LogCategory::kServer, spdlog::level::warn, "viewer: browser calls still running at shutdown");
  m.io.stop();
  m.thread.join();
}

std::string HttpServer::url() const {
  return std::string(impl_->secure() ? "https" : "http") + "://" + impl_->options.host + ":" +
         std::to_string(impl_->port) + "/";
}

}  // namespace guff::server
