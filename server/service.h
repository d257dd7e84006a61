#pragma once
// The gRPC callback service (proto/guff/v1/guff.proto). Reactions run on gRPC's threads and never
// touch the World: they authenticate and check the request's own values there, then post the rest
// to the io thread (which owns the World, the ownership table and the stream list) and finish
// the call from there. GetServerInfo, ListTypes and GetTypeAssets answer from immutable or atomic state at once.
// Every refusal after authentication is logged (method, status), rate-limited (log.h).

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "auth.h"
#include "guff/v1/guff.grpc.pb.h"
#include "guff/world/world.h"
#include "guff_server.h"
#include "log.h"
#include "shot_history.h"
#include "snapshot_download.h"
#include "stream_registry.h"
#include "type_catalogue.h"

namespace guff::server {

// The load figures GetServerInfo reports: written by the io thread once per tick (or per
// one-second window), read by any thread.
struct ServerStats {
  std::atomic<double> world_ms{0.0}, fan_out_ms{0.0}, us_per_character_frame{0.0};
  std::atomic<double> character_cost_us{0.0}, predicted_world_ms{0.0};  // admission (world/tick_cost.h)
  std::atomic<uint64_t> tick{0}, late{0}, encodes{0}, character_frames{0}, skips{0};
  std::atomic<uint32_t> characters{0}, streams{0};
  // Once a second (the io thread): the costliest streams and the per-format encode times.
  mutable std::mutex costs_mu;
  std::vector<guff::v1::StreamCost> costliest;  // under costs_mu
  std::vector<guff::v1::FormatCost> formats;    // under costs_mu
};

// What the service works on; all owned by the server and outliving the service.
struct ServiceParts {
  const ServerOptions& options;
  boost::asio::io_context& io;
  const std::atomic<bool>& stopping;
  const Authenticator& auth;
  Ownership& owners;    // io thread
  world::World& world;  // io thread
  const TypeCatalogue& types;
  StreamRegistry& streams;
  const ServerStats& stats;
  Log& log;
  const ShotHistory& shots;  // io thread
};

class Service final : public guff::v1::Guff::CallbackService {
 public:
  // Installs the handlers of strict_parsing.h: unary requests and stream reports that do not
  // parse get INVALID_ARGUMENT (after authentication).
  explicit Service(ServiceParts parts);

  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* ctx, const guff::v1::GetServerInfoRequest*,
                                          guff::v1::ServerInfo* reply) override;
  grpc::ServerUnaryReactor* ListTypes(grpc::CallbackServerContext* ctx, const guff::v1::ListTypesRequest*,
                                      guff::v1::ListTypesReply* reply) override;
  grpc::ServerUnaryReactor* GetTypeAssets(grpc::CallbackServerContext* ctx, const guff::v1::GetTypeAssetsRequest* req,
                                          guff::v1::TypeAssets* reply) override;
  grpc::ServerUnaryReactor* Spawn(grpc::CallbackServerContext* ctx, const guff::v1::SpawnRequest* req,
                                  guff::v1::SpawnReply* reply) override;
  grpc::ServerUnaryReactor* Despawn(grpc::CallbackServerContext* ctx, const guff::v1::DespawnRequest* req,
                                    guff::v1::DespawnReply*) override;
  grpc::ServerUnaryReactor* Command(grpc::CallbackServerContext* ctx, const guff::v1::CommandRequest* req,
                                    guff::v1::CommandReply* reply) override;
  grpc::ServerUnaryReactor* GetSnapshot(grpc::CallbackServerContext* ctx, const guff::v1::GetSnapshotRequest* req,
                                        guff::v1::Snapshot* reply) override;
  // The binary snapshot in chunks (snapshot_download.h), served through the strict parser.
  grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* download(grpc::CallbackServerContext* ctx,
                                                              const guff::v1::DownloadSnapshotRequest* req);

 private:
  // Stream, with its reports read as bytes (stream_registry.h parses them).
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* stream(grpc::CallbackServerContext* ctx);
  // Serves `method` through ParsingUnaryHandler (strict_parsing.h), calling `fn`.
  template <class Request, class Reply>
  void parse_strictly(const char* method,
                      grpc::ServerUnaryReactor* (Service::*fn)(grpc::CallbackServerContext*, const Request*, Reply*));
  // A request that did not parse: UNAUTHENTICATED without a valid token, else `status`, logged.
  grpc::ServerUnaryReactor* refuse(grpc::CallbackServerContext* ctx, std::string_view method,
                                   const grpc::Status& status);
  grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* refuse_download(grpc::CallbackServerContext* ctx,
                                                                     const grpc::Status& status);
  // Authenticates and checks the server is not stopping; false when it finished `reactor` (the
  // refusal logged).
  bool admit(grpc::CallbackServerContext* ctx, std::string_view method, grpc::ServerUnaryReactor* reactor,
             Caller* caller);
  // io thread: GetSnapshot's summaries of the world.
  void fill_snapshot(guff::v1::Snapshot& reply);
  // Authenticates, then runs fn(caller) on the io thread and finishes the call with its status.
  template <typename Fn>
  grpc::ServerUnaryReactor* on_io(grpc::CallbackServerContext* ctx, std::string_view method, Fn fn);
  // Finishes `reactor` with `status`, logging a refusal.
  void finish(grpc::ServerUnaryReactor* reactor, std::string_view method, const std::string& peer,
              const grpc::Status& status);
  grpc::Status command(const Caller& caller, const guff::v1::CommandRequest& req, guff::v1::CommandReply& reply);

  ServiceParts p_;
  std::vector<world::CharacterId> ids_;  // io thread (GetSnapshot)
  SnapshotRateLimit snapshot_rate_;      // io thread
  SnapshotEncoder snapshot_encoder_;     // last: its thread ends first
};

}  // namespace guff::server
