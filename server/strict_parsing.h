#pragma once
// Requests that do not parse get INVALID_ARGUMENT with a message, not gRPC's defaults.
//
// gRPC's generated callback handler answers a unary request whose bytes are not its message with
// UNIMPLEMENTED and an empty message (it drops the parse status), which a client cannot tell
// from a method the server lacks. ParsingUnaryHandler wraps that handler: the parse is gRPC's
// own, but a failed one is turned into a call of `refuse` (which authenticates first, so a
// client without a token learns nothing more) with INVALID_ARGUMENT. The Stream's reports are
// read as raw bytes and parsed by the stream itself (stream_registry.h) for the same reason: a
// report that does not parse would otherwise end the read chain like a client's WritesDone.
//
// These use grpc::internal::CallbackUnaryHandler and MethodHandler, the classes the generated
// code itself is made of (gRPC 1.51, Debian 12). Thread: RunHandler runs on a gRPC thread and
// calls the method (or `refuse`) on it before returning.

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/server_callback_handlers.h>

#include <functional>
#include <string>
#include <utility>

namespace guff::server {

template <class Request, class Reply>
class ParsingUnaryHandler final : public grpc::internal::MethodHandler {
 public:
  using Method = std::function<grpc::ServerUnaryReactor*(grpc::CallbackServerContext*, const Request*, Reply*)>;
  using Refuse = std::function<grpc::ServerUnaryReactor*(grpc::CallbackServerContext*, const grpc::Status&)>;

  ParsingUnaryHandler(Method method, Refuse refuse)
      : method_(std::move(method)),
        refuse_(std::move(refuse)),
        inner_([this](grpc::CallbackServerContext* ctx, const Request* request, Reply* reply) {
          if (unparsed_)
            return refuse_(ctx, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                             "the request does not parse as " +
                                                 std::string(Request::descriptor()->full_name()) +
                                                 " (protobuf wire format)"));
          return method_(ctx, request, reply);
        }) {}

  void RunHandler(const HandlerParameter& param) override {
    if (param.status.ok()) {
      inner_.RunHandler(param);
      return;
    }
    // The inner handler made its message holder in Deserialize whatever the outcome; with an OK
    // status it calls the lambda above, which sees unparsed_ (same thread, before it returns).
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
  grpc::internal::CallbackUnaryHandler<Request, Reply> inner_;
};

}  // namespace guff::server
