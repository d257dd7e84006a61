#pragma once
// The browser side of guffd: one WebPeer per WebSocket (web_protocol.h has the messages). A peer
// does not serve anything itself: it makes the browser's calls and its stream real gRPC calls
// of guffd's own Service over gRPC's in-process channel (grpc::Server::InProcessChannel), with
// the browser's token as their 'authorization: Bearer' metadata. So a browser gets exactly what
// a gRPC client gets: the same Authenticator, request checks and status codes (rpc_validation.h,
// service.cpp), and its stream is one more stream of the StreamRegistry, counted in max_streams,
// fed by the one Publisher through the registry's bounded frame queue. Nothing is encoded a second time:
// the Frame bytes the service serialised are written to the WebSocket as they are.
//
// Memory per browser is bounded: the registry's per-stream queue (stream_registry.h); here at most one frame being
// written to the socket (the peer asks the stream for the next frame only when the socket has
// taken the last one, so a slow browser makes frames drop at the registry, counted in
// Frame.drops, exactly like a slow gRPC reader); at most kMaxCallsInFlight unary calls and
// kMaxReportsWaiting reports.
//
// Threads: WebPeer's methods run on the HTTP server's io thread (one thread); the gRPC reactions
// (gRPC's threads) only post to it. WebGateway is shared by all peers; wait_idle() is for
// shutdown, from a thread that is neither.

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>

#include "log.h"

namespace guff::server {

inline constexpr int kMaxCallsInFlight = 16;  // per WebSocket; more get RESOURCE_EXHAUSTED
inline constexpr int kMaxReportsWaiting = 8;  // per WebSocket stream; more end it (RESOURCE_EXHAUSTED)
inline constexpr int kWebCallDeadlineSeconds = 30;

// Where a peer's messages go: the WebSocket session (http_server.cpp), io thread only.
class WebOutput {
 public:
  virtual ~WebOutput() = default;
  // Queues one WebSocket message: `header`, then `payload`'s bytes. A frame (`frame` true) is
  // followed, once written, by a call to WebPeer::frame_written().
  virtual void send(std::string header, grpc::ByteBuffer payload, bool frame) = 0;
  // Ends the WebSocket (close code 1008, policy violation) with `reason`.
  virtual void close(std::string reason) = 0;
};

class WebGateway {
 public:
  // `channel`: the in-process channel of the server; `io`: the HTTP server's io_context. Both,
  // and `log`, outlive the gateway.
  WebGateway(std::shared_ptr<grpc::Channel> channel, boost::asio::io_context& io, Log& log);

  // Blocks until every call and stream the peers started has finished (its OnDone ran); false
  // when that takes longer than `seconds`.
  bool wait_idle(double seconds);

  boost::asio::io_context& io() { return io_; }
  grpc::GenericStub& stub() { return stub_; }
  Log& log() { return log_; }
  void call_started();
  void call_finished();  // any thread, the last thing a finished call does with the gateway

 private:
  std::shared_ptr<grpc::Channel> channel_;
  grpc::GenericStub stub_;
  boost::asio::io_context& io_;
  Log& log_;
  std::mutex mu_;
  std::condition_variable idle_;
  int live_ = 0;
};

class WebStreamBridge;  // web_stream.cpp: the Stream call of a peer
struct WebCall;         // web_stream.cpp: one unary call

class WebPeer : public std::enable_shared_from_this<WebPeer> {
 public:
  // `out` is the session (it calls closed() before it goes); `number` names it in the log.
  WebPeer(WebGateway& gateway, WebOutput* out, uint64_t number);
  ~WebPeer();

  // One WebSocket message from the browser.
  void on_message(std::string_view data);
  // The frame last sent is written: the stream may deliver the next one.
  void frame_written();
  // The socket is gone: cancels the calls and the stream; nothing is sent any more.
  void closed();

  // From the posted gRPC reactions.
  void call_done(WebCall& call, const grpc::Status& status);
  void frame_arrived(WebStreamBridge* bridge);
  void stream_done(WebStreamBridge* bridge, const grpc::Status& status);

  uint64_t number() const { return number_; }  // the session's number in guffd's log

 private:
  void start_call(uint32_t id, std::string_view method, std::string_view request);
  void send_report(std::string_view report);
  void reply(uint32_t id, const grpc::Status& status, grpc::ByteBuffer payload);

  WebGateway& gateway_;
  WebOutput* out_;
  const uint64_t number_;
  bool hello_ = false;
  std::string token_;
  std::unordered_map<WebCall*, std::shared_ptr<WebCall>> calls_;
  std::shared_ptr<WebStreamBridge> stream_;
};

}  // namespace guff::server
