#include "auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <algorithm>

#include "log.h"

namespace guff::server {
namespace {

// SHA-256 of `text` (OpenSSL's libcrypto, which gRPC's TLS links anyway).
std::array<unsigned char, 32> sha256(std::string_view text) {
  std::array<unsigned char, 32> d{};
  unsigned int n = 0;
  EVP_Digest(text.data(), text.size(), d.data(), &n, EVP_sha256(), nullptr);
  return d;
}

}  // namespace

std::string Caller::label() const {
  return token_index < 0 ? "anonymous" : "token #" + std::to_string(token_index + 1);
}

std::shared_ptr<const Authenticator::Tokens> Authenticator::make(const std::vector<std::string>& tokens) {
  auto t = std::make_shared<Tokens>();
  t->tokens = tokens;
  for (const std::string& token : tokens) t->digests.push_back(sha256(token));
  return t;
}

Authenticator::Authenticator(std::vector<std::string> tokens, Log* log) : tokens_(make(tokens)), log_(log) {}

bool Authenticator::required() const {
  std::lock_guard lock(mu_);
  return !tokens_->tokens.empty();
}

bool Authenticator::replace(const std::vector<std::string>& tokens) {
  if (tokens.empty()) return false;
  auto next = make(tokens);
  std::lock_guard lock(mu_);
  tokens_ = std::move(next);
  return true;
}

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
  std::shared_ptr<const Tokens> tokens;
  {
    std::lock_guard lock(mu_);
    tokens = tokens_;
  }
  if (tokens->tokens.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  const auto it = md.find("authorization");
  if (it == md.end()) return fail(ctx, method, "missing 'authorization: Bearer <token>' metadata");
  const std::string_view value(it->second.data(), it->second.size());
  constexpr std::string_view kBearer = "Bearer ";
  if (value.substr(0, kBearer.size()) != kBearer) return fail(ctx, method, "authorization must be 'Bearer <token>'");
  const std::string_view token = value.substr(kBearer.size());
  // Fixed-size digests compared in constant time, every one of them: neither the length nor
  // a shared prefix of a guess shows in the time taken.
  const Digest presented = sha256(token);
  int found = -1;
  for (size_t k = 0; k < tokens->digests.size(); ++k) {
    const bool same = CRYPTO_memcmp(presented.data(), tokens->digests[k].data(), presented.size()) == 0;
    if (same && found < 0) found = static_cast<int>(k);
  }
  if (found < 0) return fail(ctx, method, "unknown token");
  caller->token = tokens->tokens[static_cast<size_t>(found)];
  caller->token_index = found;
  return grpc::Status::OK;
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

grpc::Status Ownership::check_entity(const world::World& world, const std::string& token, world::EntityId id) const {
  const auto entities = world.entities();
  if (id == world::kNoId ||
      std::none_of(entities.begin(), entities.end(), [id](const world::Entity& e) { return e.id == id; }))
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "no entity " + std::to_string(id));
  // An entity nobody recorded (the snapshot's, the demo's) is the server's: "".
  const auto it = entity_owners_.find(id);
  const std::string_view owner = it == entity_owners_.end() ? std::string_view() : std::string_view(it->second);
  if (enforced_ && owner != token)
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        "entity " + std::to_string(id) + " was added by another client");
  return grpc::Status::OK;
}

}  // namespace guff::server
