#include "web_stream.h"

#include <boost/asio/post.hpp>
#include <chrono>
#include <deque>

#include "guff/v1/guff.pb.h"
#include "rpc_validation.h"
#include "web_protocol.h"

namespace guff::server {

namespace asio = boost::asio;

namespace {

grpc::ByteBuffer bytes_of(std::string_view data) {
  grpc::Slice slice(data.data(), data.size());  // copies
  return grpc::ByteBuffer(&slice, 1);
}

void set_call_options(grpc::ClientContext& ctx, const std::string& token) {
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
}

const std::string kServicePrefix = "/guff.v1.Guff/";

}  // namespace

// ---- WebGateway ------------------------------------------------------------------------------
WebGateway::WebGateway(std::shared_ptr<grpc::Channel> channel, asio::io_context& io, Log& log)
    : channel_(channel), stub_(std::move(channel)), io_(io), log_(log) {}

void WebGateway::call_started() {
  std::lock_guard lock(mu_);
  ++live_;
}

void WebGateway::call_finished() {
  std::lock_guard lock(mu_);
  if (--live_ == 0) idle_.notify_all();
}

bool WebGateway::wait_idle(double seconds) {
  std::unique_lock lock(mu_);
  return idle_.wait_for(lock, std::chrono::duration<double>(seconds), [this] { return live_ == 0; });
}

// ---- one unary call --------------------------------------------------------------------------
struct WebCall {
  uint32_t id = 0;
  std::string method;  // "/guff.v1.Guff/Name"; alive while the call runs
  grpc::ClientContext ctx;
  grpc::ByteBuffer request, response;
};

// ---- the stream --------------------------------------------------------------------------------
// The peer's Stream call. The peer starts reads and writes from the io thread, outside the
// reactions, so the bridge holds the call open (AddHold) until it will start no more: when the
// read chain ends or the peer cancels with no read outstanding.
class WebStreamBridge final : public grpc::ClientBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  WebStreamBridge(WebGateway& gateway, std::shared_ptr<WebPeer> peer) : gateway_(gateway), peer_(std::move(peer)) {}

  // io thread, once: the first report opens the call.
  void start(std::shared_ptr<WebStreamBridge> self, const std::string& token, grpc::ByteBuffer first) {
    self_ = std::move(self);
    set_call_options(ctx_, token);
    gateway_.call_started();
    gateway_.stub().PrepareBidiStreamingCall(&ctx_, kServicePrefix + "Stream", grpc::StubOptions(), this);
    std::lock_guard lock(mu_);
    AddHold();
    held_ = true;
    writing_ = true;
    write_buf_ = std::move(first);
    StartWrite(&write_buf_);
    reading_ = true;
    StartRead(&read_buf_);
    StartCall();
  }

  // io thread: another report; false when too many wait (the caller ends the stream). A plain
  // acknowledgement (ack_tick only) waits in a slot of its own that the next one replaces: the
  // viewer acknowledges every delta frame, and only the newest matters.
  bool report(grpc::ByteBuffer report, bool plain_ack = false) {
    std::lock_guard lock(mu_);
    if (!held_ || closing_) return true;
    if (!writing_) {
      writing_ = true;
      write_buf_ = std::move(report);
      StartWrite(&write_buf_);
      return true;
    }
    if (plain_ack) {
      ack_ = std::move(report);
      has_ack_ = true;
      return true;
    }
    if (waiting_.size() >= static_cast<size_t>(kMaxReportsWaiting)) return false;
    waiting_.push_back(std::move(report));
    return true;
  }

  // io thread: the frame read last has been handed on; read the next.
  void resume() {
    std::lock_guard lock(mu_);
    if (!held_) return;
    if (closing_) {
      release_locked();
      return;
    }
    reading_ = true;
    StartRead(&read_buf_);
  }

  // io thread: ends the call (the peer's socket went, or the stream misbehaved). `why`, when not
  // OK, is what the browser is told instead of the CANCELLED the call ends with.
  void cancel(grpc::Status why = grpc::Status::OK) {
    std::lock_guard lock(mu_);
    if (closing_) return;
    closing_ = true;
    override_ = std::move(why);
    ctx_.TryCancel();
    if (held_ && !reading_) release_locked();
  }

  // io thread: the frame just read (moved out).
  grpc::ByteBuffer take_frame() { return std::move(read_buf_); }

 private:
  void release_locked() {
    held_ = false;
    RemoveHold();
  }

  void OnReadDone(bool ok) override {
    {
      std::lock_guard lock(mu_);
      reading_ = false;
      if (!ok) {  // the stream is ending: OnDone brings the status
        if (held_) release_locked();
        return;
      }
    }
    asio::post(gateway_.io(), [self = self_] { self->peer_->frame_arrived(self.get()); });
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mu_);
    writing_ = false;
    if (!ok || closing_ || (waiting_.empty() && !has_ack_)) {
      waiting_.clear();
      has_ack_ = false;
      return;
    }
    writing_ = true;
    if (!waiting_.empty()) {
      write_buf_ = std::move(waiting_.front());
      waiting_.pop_front();
    } else {
      write_buf_ = std::move(ack_);
      has_ack_ = false;
    }
    StartWrite(&write_buf_);
  }

  void OnDone(const grpc::Status& status) override {
    grpc::Status told = status;
    {
      std::lock_guard lock(mu_);
      if (!override_.ok()) told = override_;
    }
    // The posted work keeps the bridge alive; after call_finished() nothing here touches the gateway.
    std::shared_ptr<WebStreamBridge> self = std::move(self_);
    asio::post(gateway_.io(), [self, told] { self->peer_->stream_done(self.get(), told); });
    WebGateway& gateway = gateway_;
    self.reset();
    gateway.call_finished();
  }

  WebGateway& gateway_;
  std::shared_ptr<WebPeer> peer_;
  std::shared_ptr<WebStreamBridge> self_;  // until OnDone
  grpc::ClientContext ctx_;
  grpc::ByteBuffer read_buf_;

  std::mutex mu_;  // the io thread and gRPC's reactions
  grpc::ByteBuffer write_buf_;
  std::deque<grpc::ByteBuffer> waiting_;
  grpc::ByteBuffer ack_;  // the newest plain acknowledgement not yet written
  bool has_ack_ = false;
  bool held_ = false, reading_ = false, writing_ = false, closing_ = false;
  grpc::Status override_;
};

// ---- WebPeer ---------------------------------------------------------------------------------
WebPeer::WebPeer(WebGateway& gateway, WebOutput* out, uint64_t number)
    : gateway_(gateway), out_(out), number_(number) {}

WebPeer::~WebPeer() = default;

void WebPeer::on_message(std::string_view data) {
  if (out_ == nullptr) return;
  web::ClientMessage m;
  std::string error;
  if (!web::parse_client_message(data, m, error)) {
    out_->close(error);
    return;
  }
  if (!hello_ && m.kind != web::Kind::kHello) {
    out_->close("the first message must be HELLO (the token)");
    return;
  }
  switch (m.kind) {
    case web::Kind::kHello:
      if (hello_) {
        out_->close("HELLO twice");
        return;
      }
      hello_ = true;
      token_ = std::string(m.token);
      return;
    case web::Kind::kCall: start_call(m.call_id, m.method, m.payload); return;
    case web::Kind::kReport: send_report(m.payload); return;
    default: out_->close("not a browser message"); return;
  }
}

void WebPeer::start_call(uint32_t id, std::string_view method, std::string_view request) {
  if (method == "Stream") {
    reply(id, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "the stream is opened by a REPORT message"), {});
    return;
  }
  if (calls_.size() >= static_cast<size_t>(kMaxCallsInFlight)) {
    reply(id,
          grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                       "at most " + std::to_string(kMaxCallsInFlight) + " calls in flight per WebSocket"),
          {});
    return;
  }
  auto call = std::make_shared<WebCall>();
  call->id = id;
  call->method = kServicePrefix + std::string(method);
  call->request = bytes_of(request);
  set_call_options(call->ctx, token_);
  call->ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(kWebCallDeadlineSeconds));
  calls_.emplace(call.get(), call);
  gateway_.call_started();
  WebGateway& gateway = gateway_;
  gateway_.stub().UnaryCall(&call->ctx, call->method, grpc::StubOptions(), &call->request, &call->response,
                            [call, self = shared_from_this(), &gateway](grpc::Status status) {
                              asio::post(gateway.io(), [call, self, status] { self->call_done(*call, status); });
                              gateway.call_finished();
                            });
}

void WebPeer::call_done(WebCall& call, const grpc::Status& status) {
  const auto it = calls_.find(&call);
  if (it == calls_.end()) return;
  const std::shared_ptr<WebCall> keep = std::move(it->second);
  calls_.erase(it);
  reply(call.id, status, status.ok() ? std::move(call.response) : grpc::ByteBuffer());
}

void WebPeer::reply(uint32_t id, const grpc::Status& status, grpc::ByteBuffer payload) {
  if (out_ == nullptr) return;
  out_->send(web::reply_header(id, static_cast<uint32_t>(status.error_code()), status.error_message()),
             std::move(payload), false);
}

void WebPeer::send_report(std::string_view report) {
  if (!stream_) {
    stream_ = std::make_shared<WebStreamBridge>(gateway_, shared_from_this());
    stream_->start(stream_, token_, bytes_of(report));
    return;
  }
  // A plain acknowledgement (delta formats: only ack_tick set) may replace an older one waiting.
  guff::v1::ClientReport parsed;
  const bool plain_ack = parsed.ParseFromArray(report.data(), static_cast<int>(report.size())) &&
                         parsed.ack_tick() != 0 && !parsed.missing_baseline() && !changes_settings(parsed);
  if (!stream_->report(bytes_of(report), plain_ack))
    stream_->cancel(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                 "more than " + std::to_string(kMaxReportsWaiting) + " reports waiting"));
}

void WebPeer::frame_arrived(WebStreamBridge* bridge) {
  if (out_ == nullptr || bridge != stream_.get()) {
    bridge->resume();  // a stream being cancelled: lets it release its hold
    return;
  }
  out_->send(std::string(1, web::kFrameHeader), bridge->take_frame(), true);
}

void WebPeer::frame_written() {
  if (stream_) stream_->resume();
}

void WebPeer::stream_done(WebStreamBridge* bridge, const grpc::Status& status) {
  if (bridge != stream_.get()) return;
  stream_.reset();
  if (out_ != nullptr)
    out_->send(web::stream_end(static_cast<uint32_t>(status.error_code()), status.error_message()), {}, false);
}

void WebPeer::closed() {
  out_ = nullptr;
  for (auto& [raw, call] : calls_) call->ctx.TryCancel();
  if (stream_) stream_->cancel();
  // The calls finish on their own (call_done finds them here and drops them); the stream's last
  // reaction posts stream_done, which then finds it gone.
  stream_.reset();
}

}  // namespace guff::server
