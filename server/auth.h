#pragma once
// Authentication (bearer tokens) and ownership (who spawned each character, who added each entity).
//
// Authenticator is safe from any thread (gRPC reactions call check(); the io thread calls
// replace() when guffd reloads its token file on SIGHUP). Ownership is the io thread's, like the
// World whose characters and entities it describes.

#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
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

  // Whether calls need a token. Fixed at construction or by the first replace() with tokens: a
  // server started with tokens never opens up (replace() refuses an empty list).
  bool required() const;
  // Checks the call's 'authorization: Bearer <token>' metadata; UNAUTHENTICATED (and one log line:
  // peer, method, reason) when it is missing, malformed or unknown. `method` is for the log.
  // The comparison takes the same time whatever the presented token shares with a configured
  // one, its length included: SHA-256 digests (fixed size) are compared in constant time, and
  // every configured token's digest is compared.
  grpc::Status check(const grpc::CallbackServerContext* ctx, std::string_view method, Caller* caller) const;
  // Any thread: the tokens from now on (calls in progress and open streams keep the caller they
  // authenticated as). False, changing nothing, for an empty list.
  bool replace(const std::vector<std::string>& tokens);

 private:
  using Digest = std::array<unsigned char, 32>;
  grpc::Status fail(const grpc::CallbackServerContext* ctx, std::string_view method, const char* reason) const;

  // Immutable once published; check() takes a reference under the mutex and compares outside it.
  struct Tokens {
    std::vector<std::string> tokens;
    std::vector<Digest> digests;
  };
  static std::shared_ptr<const Tokens> make(const std::vector<std::string>& tokens);

  mutable std::mutex mu_;
  std::shared_ptr<const Tokens> tokens_;
  Log* log_;
};

// Who spawned each character and who added each entity (its Caller::token; "" for what the
// snapshot, the demo or an open server made). io thread only.
class Ownership {
 public:
  explicit Ownership(bool enforced) : enforced_(enforced) {}
  // Before the io thread starts: tokens turn ownership checks on.
  void set_enforced(bool enforced) { enforced_ = enforced; }

  void set(world::CharacterId id, std::string owner) { owners_[id] = std::move(owner); }
  void erase(world::CharacterId id) { owners_.erase(id); }
  // The owner of `id` ("" when unknown).
  std::string owner(world::CharacterId id) const;
  // May `token` control `id`? NOT_FOUND for an unknown character, PERMISSION_DENIED for another
  // client's character when tokens are enforced.
  grpc::Status check_control(const world::World& world, const std::string& token, world::CharacterId id) const;

  // Entities, likewise: NOT_FOUND for an unknown entity, PERMISSION_DENIED for another client's.
  void set_entity(world::EntityId id, std::string owner) { entity_owners_[id] = std::move(owner); }
  void erase_entity(world::EntityId id) { entity_owners_.erase(id); }
  grpc::Status check_entity(const world::World& world, const std::string& token, world::EntityId id) const;

 private:
  bool enforced_;
  std::unordered_map<world::CharacterId, std::string> owners_;
  std::unordered_map<world::EntityId, std::string> entity_owners_;
};

}  // namespace guff::server
