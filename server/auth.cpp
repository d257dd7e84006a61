#include "auth.h"

#include "log.h"

namespace guff::server {

std::string Caller::label() const {
  return token_index < 0 ? "anonymous" : "token #" + std::to_string(token_index + 1);
}

Authenticator::Authenticator(std::vector<std::string> tokens, Log* log) : tokens_(std::move(tokens)), log_(log) {}

grpc::Status Authenticator::fail(const grpc::CallbackServerContext* ctx, std::string_view method,
                                 const char* reason) const {
  if (log_ != nullptr)
    log_->write(LogCategory::kAuthFailure, spdlog::level::warn, "auth failure: peer={} method={} reason={}",
                printable(ctx->peer()), method, reason);
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, reason);
}

grpc::Status Authenticator::check(const grpc::CallbackServerContext* ctx, std::string_view method,
                                  Caller* caller) const {
  *caller = Caller{};
  if (tokens_.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) return fail(ctx, method, "missing 'authorization: Bearer <token>' metadata");
  const std::string_view value(it->second.data(), it->second.size());
  constexpr std::string_view kBearer = "Bearer ";
  if (value.substr(0, kBearer.size()) != kBearer) return fail(ctx, method, "authorization must be 'Bearer <token>'");
  const std::string_view token = value.substr(kBearer.size());
  for (size_t k = 0; k < tokens_.size(); ++k) {
    const std::string& t = tokens_[k];
    // Compare every byte so the time does not say how much of a guess was right.
    if (t.size() != token.size()) continue;
    unsigned diff = 0;
    for (size_t i = 0; i < t.size(); ++i) diff |= static_cast<unsigned>(t[i] ^ token[i]);
    if (diff == 0) {
      caller->token = std::string(token);
      caller->token_index = static_cast<int>(k);
      return grpc::Status::OK;
    }
  }
  return fail(ctx, method, "unknown token");
}

std::string Ownership::owner(world::CharacterId id) const {
  const auto it = owners_.find(id);
  return it == owners_.end() ? std::string() : it->second;
}

grpc::Status Ownership::check_control(const world::World& world, const std::string& token,
                                      world::CharacterId id) const {
  const auto it = owners_.find(id);
  if (it == owners_.end() || !world.contains(id))
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "no character " + std::to_string(id));
  if (enforced_ && it->second != token)
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        "character " + std::to_string(id) + " was spawned by another client");
  return grpc::Status::OK;
}

}  // namespace guff::server
