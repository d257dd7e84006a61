#pragma once
// Requests that do not parse get INVALID_ARGUMENT with a message, not gRPC's defaults.
//
// gRPC's generated callback handlers answer a request whose bytes are not its message with
// UNIMPLEMENTED and an empty message (they drop the parse status), which a client cannot tell
// from a method the server lacks. ParsingHandler wraps such a handler (unary or server
// streaming): the parse is gRPC's own, but a failed one is turned into a call of `refuse` (which
// authenticates first, so a client without a token learns nothing more) with INVALID_ARGUMENT.
// The Stream's reports are read as raw bytes and parsed by the stream itself
// (stream_registry.h) for the same reason: a report that does not parse would otherwise end the
// read chain like a client's WritesDone.
//
// These use grpc::internal::CallbackUnaryHandler, CallbackServerStreamingHandler and
// MethodHandler, the classes the generated code itself is made of (gRPC 1.51, Debian 12).
// Thread: RunHandler runs on a gRPC thread and calls the method (or `refuse`) on it before
// returning.

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/server_callback_handlers.h>

#include <functional>
#include <string>
#include <utility>

namespace guff::server {

// Inner: the generated handler class; Reactor: what the method returns; Out...: the reply
// argument of a unary method (none for a server-streaming one).
template <class Request, class Inner, class Reactor, class... Out>
class ParsingHandler final : public grpc::internal::MethodHandler {
 public:
  using Method = std::function<Reactor*(grpc::CallbackServerContext*, const Request*, Out*...)>;
  using Refuse = std::function<Reactor*(grpc::CallbackServerContext*, const grpc::Status&)>;

  ParsingHandler(Method method, Refuse refuse)
      : method_(std::move(method)),
        refuse_(std::move(refuse)),
        inner_([this](grpc::CallbackServerContext* ctx, const Request* request, Out*... out) {
          if (unparsed_)
            return refuse_(ctx, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                             "the request does not parse as " +
                                                 std::string(Request::descriptor()->full_name()) +
                                                 " (protobuf wire format)"));
          return method_(ctx, request, out...);
        }) {}

  void RunHandler(const HandlerParameter& param) override {
    if (param.status.ok()) {
      inner_.RunHandler(param);
      return;
    }
    // With an OK status the inner handler calls the lambda above (on this thread, before it
    // returns), which sees unparsed_ and never reads the request.
    const HandlerParameter parsed(param.call, param.server_context, param.request, grpc::Status::OK,
                                  param.internal_data, param.call_requester);
    unparsed_ = true;
    inner_.RunHandler(parsed);
    unparsed_ = false;
  }

  void* Deserialize(grpc_call* call, grpc_byte_buffer* request, grpc::Status* status, void** handler_data) override {
    return inner_.Deserialize(call, request, status, handler_data);
  }

 private:
  static inline thread_local bool unparsed_ = false;
  Method method_;
  Refuse refuse_;
  Inner inner_;
};

template <class Request, class Reply>
using ParsingUnaryHandler =
    ParsingHandler<Request, grpc::internal::CallbackUnaryHandler<Request, Reply>, grpc::ServerUnaryReactor, Reply>;
template <class Request, class Reply>
using ParsingServerStreamingHandler =
    ParsingHandler<Request, grpc::internal::CallbackServerStreamingHandler<Request, Reply>,
                   grpc::ServerWriteReactor<Reply>>;

// A write reactor that only finishes with `status` (a refused server-streaming call).
template <class Reply>
class RefusedWriteReactor final : public grpc::ServerWriteReactor<Reply> {
 public:
  explicit RefusedWriteReactor(const grpc::Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace guff::server
