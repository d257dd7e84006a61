#pragma once
// Authentication (bearer tokens) and ownership (who spawned each character).
//
// Authenticator is immutable after construction and safe from any thread (gRPC reactions call
// it). Ownership is the io thread's, like the World whose characters it describes.

#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "guff/world/world.h"

namespace guff::server {

class Log;

// Who is calling: the token it presented ("" without authentication) and that token's place in
// the configured list (-1 without authentication), which is what logs show instead of the token.
struct Caller {
  std::string token;
  int token_index = -1;
  std::string label() const;  // "token #k" or "anonymous"
};

class Authenticator {
 public:
  // No tokens: every call is allowed (the caller is anonymous). `log` may be null.
  Authenticator(std::vector<std::string> tokens, Log* log);

  bool required() const { return !tokens_.empty(); }
  // Checks the call's 'authorization: Bearer <token>' metadata; UNAUTHENTICATED (and one log line:
  // peer, method, reason) when it is missing, malformed or unknown. `method` is for the log.
  grpc::Status check(const grpc::CallbackServerContext* ctx, std::string_view method, Caller* caller) const;

 private:
  grpc::Status fail(const grpc::CallbackServerContext* ctx, std::string_view method, const char* reason) const;

  std::vector<std::string> tokens_;
  Log* log_;
};

// Who spawned each character (its Caller::token; "" for characters of the snapshot, the demo or
// an open server). io thread only.
class Ownership {
 public:
  explicit Ownership(bool enforced) : enforced_(enforced) {}

  void set(world::CharacterId id, std::string owner) { owners_[id] = std::move(owner); }
  void erase(world::CharacterId id) { owners_.erase(id); }
  // The owner of `id` ("" when unknown).
  std::string owner(world::CharacterId id) const;
  // May `token` control `id`? NOT_FOUND for an unknown character, PERMISSION_DENIED for another
  // client's character when tokens are enforced.
  grpc::Status check_control(const world::World& world, const std::string& token, world::CharacterId id) const;

 private:
  bool enforced_;
  std::unordered_map<world::CharacterId, std::string> owners_;
};

}  // namespace guff::server
