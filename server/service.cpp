#include "service.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>

#include "guff/base/assert.h"
#include "guff/base/suggest.h"
#include "rpc_validation.h"
#include "server_limits.h"
#include "strict_parsing.h"

#ifndef GUFF_VERSION
#error "GUFF_VERSION (the project's version) is set by server/CMakeLists.txt"
#endif

namespace guff::server {

namespace asio = boost::asio;

namespace {

// The character an event, a forced state or damage acts on (the caller must control it first);
// nullopt for the commands that act on entities or the world.
std::optional<world::CharacterId> controlled_character(const guff::v1::CommandRequest& req) {
  switch (req.command_case()) {
    case guff::v1::CommandRequest::kEvent: return req.event().id();
    case guff::v1::CommandRequest::kForceState: return req.force_state().id();
    case guff::v1::CommandRequest::kDamage: return req.damage().id();
    default: return std::nullopt;
  }
}

// The entity a move or a shot acts with (the caller must have added it); nullopt otherwise.
// What a shot hits is the game's rule, not ownership: any character on the ray (docs/network.md).
std::optional<world::EntityId> controlled_entity(const guff::v1::CommandRequest& req) {
  switch (req.command_case()) {
    case guff::v1::CommandRequest::kMoveEntity: return req.move_entity().entity();
    case guff::v1::CommandRequest::kFire: return req.fire().shooter();
    default: return std::nullopt;
  }
}

// Admission by measured cost (ServerOptions::tick_budget_share, guff/world/tick_cost.h): refuses
// a spawn of `type` when the world's estimated update time with one more of it would pass the
// share of the tick budget. Before any tick measured a character, everything is admitted (the
// first ticks measure; max_characters still bounds the world).
grpc::Status admit_by_cost(const world::World& world, const world::CharacterType& type, const ServerOptions& o,
                           const ServerStats& stats) {
  if (o.tick_budget_share <= 0.0) return grpc::Status::OK;
  const world::TickCostEstimator& cost = world.cost_estimate();
  size_t index = 0;
  while (index < world.types().size() && world.types()[index].get() != &type) ++index;
  const double each_ns = cost.estimate_ns(index);
  if (each_ns <= 0.0) return grpc::Status::OK;
  double now_ns = 0.0;
  for (size_t t = 0; t < world.types().size(); ++t)
    now_ns += static_cast<double>(world.num_characters(t)) * cost.estimate_ns(t);
  const double tick_ms = 1000.0 / o.tick_rate, allowed_ms = o.tick_budget_share * tick_ms;
  const double after_ms = (now_ns + each_ns) * 1e-6;
  if (after_ms <= allowed_ms) return grpc::Status::OK;
  return grpc::Status(
      grpc::StatusCode::RESOURCE_EXHAUSTED,
      fmt::format("admission: one more '{}' would take the world to about {:.3f} ms per tick, over its share {:g} "
                  "of the {:.2f} ms tick ({:.3f} ms); measured {:.2f} us per '{}' per tick{}; {} characters now "
                  "need about {:.3f} ms (world time over the last second {:.3f} ms); despawn some, or raise "
                  "--tick-budget-share or lower --tick-rate",
                  type.name(), after_ms, o.tick_budget_share, tick_ms, allowed_ms, each_ns * 1e-3, type.name(),
                  cost.measured(index) ? "" : " (its type not measured yet: the costliest measured type's)",
                  world.num_characters(), now_ns * 1e-6, stats.world_ms.load(std::memory_order_relaxed)));
}

// The index of `method` in guff.v1.Guff, the order the generated code marks its methods by.
int method_index(const char* method) {
  const auto* service = guff::v1::GetServerInfoRequest::descriptor()->file()->FindServiceByName("Guff");
  const auto* m = service == nullptr ? nullptr : service->FindMethodByName(method);
  GUFF_ASSERT(m != nullptr);  // a name of guff.proto's service
  return m->index();
}

}  // namespace

Service::Service(ServiceParts parts)
    : p_(parts), snapshot_encoder_(limits::kMaxSnapshotDownloads, parts.options.snapshot_download_seconds, parts.log) {
  parse_strictly("GetServerInfo", &Service::GetServerInfo);
  parse_strictly("ListTypes", &Service::ListTypes);
  parse_strictly("GetTypeAssets", &Service::GetTypeAssets);
  parse_strictly("Spawn", &Service::Spawn);
  parse_strictly("Despawn", &Service::Despawn);
  parse_strictly("Command", &Service::Command);
  parse_strictly("GetSnapshot", &Service::GetSnapshot);
  MarkMethodCallback(method_index("DownloadSnapshot"),
                     new ParsingServerStreamingHandler<guff::v1::DownloadSnapshotRequest, guff::v1::SnapshotChunk>(
                         [this](grpc::CallbackServerContext* ctx, const guff::v1::DownloadSnapshotRequest* req) {
                           return download(ctx, req);
                         },
                         [this](grpc::CallbackServerContext* ctx, const grpc::Status& status) {
                           return refuse_download(ctx, status);
                         }));
  MarkMethodRawCallback(method_index("Stream"),
                        new grpc::internal::CallbackBidiHandler<grpc::ByteBuffer, grpc::ByteBuffer>(
                            [this](grpc::CallbackServerContext* ctx) { return stream(ctx); }));
}

template <class Request, class Reply>
void Service::parse_strictly(const char* method, grpc::ServerUnaryReactor* (Service::*fn)(grpc::CallbackServerContext*,
                                                                                          const Request*, Reply*)) {
  MarkMethodCallback(method_index(method),
                     new ParsingUnaryHandler<Request, Reply>(
                         [this, fn](grpc::CallbackServerContext* ctx, const Request* request, Reply* reply) {
                           return (this->*fn)(ctx, request, reply);
                         },
                         [this, method](grpc::CallbackServerContext* ctx, const grpc::Status& status) {
                           return refuse(ctx, method, status);
                         }));
}

grpc::ServerUnaryReactor* Service::refuse(grpc::CallbackServerContext* ctx, std::string_view method,
                                          const grpc::Status& status) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  if (grpc::Status auth = p_.auth.check(ctx, method, &caller); !auth.ok()) {
    reactor->Finish(auth);  // logged by the authenticator
    return reactor;
  }
  finish(reactor, method, ctx->peer(), status);
  return reactor;
}

void Service::finish(grpc::ServerUnaryReactor* reactor, std::string_view method, const std::string& peer,
                     const grpc::Status& status) {
  if (!status.ok())
    p_.log.write(LogCategory::kRejected, spdlog::level::warn, "rejected {} from {}: {} \"{}\"", method, printable(peer),
                 code_name(status.error_code()), printable(status.error_message()));
  reactor->Finish(status);
}

bool Service::admit(grpc::CallbackServerContext* ctx, std::string_view method, grpc::ServerUnaryReactor* reactor,
                    Caller* caller) {
  grpc::Status auth = p_.auth.check(ctx, method, caller);
  if (!auth.ok()) {  // logged by the authenticator
    reactor->Finish(auth);
    return false;
  }
  if (p_.stopping.load()) {
    finish(reactor, method, ctx->peer(), grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
    return false;
  }
  return true;
}

template <typename Fn>
grpc::ServerUnaryReactor* Service::on_io(grpc::CallbackServerContext* ctx, std::string_view method, Fn fn) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  if (!admit(ctx, method, reactor, &caller)) return reactor;
  asio::post(p_.io, [this, reactor, method, peer = ctx->peer(), caller = std::move(caller),
                     fn = std::move(fn)]() mutable { finish(reactor, method, peer, fn(caller)); });
  return reactor;
}

grpc::ServerUnaryReactor* Service::GetServerInfo(grpc::CallbackServerContext* ctx,
                                                 const guff::v1::GetServerInfoRequest*, guff::v1::ServerInfo* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  grpc::Status auth = p_.auth.check(ctx, "GetServerInfo", &caller);
  if (auth.ok()) {
    const ServerOptions& o = p_.options;
    const ServerStats& s = p_.stats;
    reply->set_version(GUFF_VERSION);
    reply->set_tick_rate_hz(static_cast<uint32_t>(std::lround(o.tick_rate)));
    reply->set_max_fps(o.max_fps);
    reply->set_max_streams(static_cast<uint32_t>(o.max_streams));
    reply->set_auth_required(p_.auth.required());
    guff::v1::ServerStats* st = reply->mutable_stats();
    st->set_tick(s.tick.load(std::memory_order_relaxed));
    st->set_characters(s.characters.load(std::memory_order_relaxed));
    st->set_streams(s.streams.load(std::memory_order_relaxed));
    st->set_tick_budget_ms(1000.0 / o.tick_rate);
    st->set_world_ms(s.world_ms.load(std::memory_order_relaxed));
    st->set_fan_out_ms(s.fan_out_ms.load(std::memory_order_relaxed));
    st->set_late_ticks(s.late.load(std::memory_order_relaxed));
    st->set_encodes(s.encodes.load(std::memory_order_relaxed));
    st->set_character_cost_us(s.character_cost_us.load(std::memory_order_relaxed));
    st->set_predicted_world_ms(s.predicted_world_ms.load(std::memory_order_relaxed));
    st->set_world_budget_ms(o.tick_budget_share * 1000.0 / o.tick_rate);
    st->set_max_characters(static_cast<uint32_t>(o.max_characters));
    st->set_character_frames(s.character_frames.load(std::memory_order_relaxed));
    st->set_fan_out_us_per_character_frame(s.us_per_character_frame.load(std::memory_order_relaxed));
    st->set_fair_share_skips(s.skips.load(std::memory_order_relaxed));
    std::lock_guard lock(s.costs_mu);
    for (const auto& c : s.costliest) *st->add_costliest_streams() = c;
    for (const auto& f : s.formats) *st->add_formats() = f;
  }
  reactor->Finish(auth);
  return reactor;
}

grpc::ServerUnaryReactor* Service::ListTypes(grpc::CallbackServerContext* ctx, const guff::v1::ListTypesRequest*,
                                             guff::v1::ListTypesReply* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  grpc::Status auth = p_.auth.check(ctx, "ListTypes", &caller);
  if (auth.ok()) *reply = p_.types.list_types();
  reactor->Finish(auth);
  return reactor;
}

grpc::ServerUnaryReactor* Service::GetTypeAssets(grpc::CallbackServerContext* ctx,
                                                 const guff::v1::GetTypeAssetsRequest* req,
                                                 guff::v1::TypeAssets* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  grpc::Status status = p_.auth.check(ctx, "GetTypeAssets", &caller);
  if (!status.ok()) {  // logged by the authenticator
    reactor->Finish(status);
    return reactor;
  }
  status = check_type_name(req->type());
  const guff::v1::TypeAssets* assets = status.ok() ? p_.types.assets(req->type(), req->clips()) : nullptr;
  if (status.ok() && assets == nullptr)
    status = grpc::Status(grpc::StatusCode::NOT_FOUND,
                          "no character type '" + req->type() + "'" + did_you_mean(req->type(), p_.types.names()));
  if (assets != nullptr) {
    if (req->has_if_hash() && req->if_hash() == assets->content_hash()) {
      // The client's copy is current: the hash and nothing else.
      reply->set_type(assets->type());
      reply->set_content_hash(assets->content_hash());
      reply->set_unchanged(true);
    } else {
      *reply = *assets;
    }
  }
  finish(reactor, "GetTypeAssets", ctx->peer(), status);
  return reactor;
}

grpc::ServerUnaryReactor* Service::Spawn(grpc::CallbackServerContext* ctx, const guff::v1::SpawnRequest* req,
                                         guff::v1::SpawnReply* reply) {
  return on_io(ctx, "Spawn", [this, req, reply](const Caller& caller) -> grpc::Status {
    if (grpc::Status s = check_spawn(*req); !s.ok()) return s;
    world::World& world = p_.world;
    const world::CharacterType* type = world.find_type(req->type());
    if (type == nullptr) return grpc::Status(grpc::StatusCode::NOT_FOUND, "no character type '" + req->type() + "'");
    // An unknown name is NOT_FOUND wherever it is (type, state, event).
    if (!req->state().empty() && type->fsm().find_state(req->state()) < 0)
      return grpc::Status(grpc::StatusCode::NOT_FOUND,
                          "no state '" + req->state() + "' in character type '" + req->type() + "'");
    const int max_characters = p_.options.max_characters;
    if (world.num_characters() >= static_cast<size_t>(max_characters))
      return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                          "the world holds its maximum of " + std::to_string(max_characters) + " characters");
    if (grpc::Status s = admit_by_cost(world, *type, p_.options, p_.stats); !s.ok()) return s;
    world::SpawnParams params;
    params.position = to_vec(req->position());
    params.heading = req->heading();
    params.state = req->state();
    auto id = world.spawn(req->type(), params);
    if (!id.ok()) return invalid(id.error().to_string());
    p_.owners.set(*id, caller.token);
    reply->set_id(*id);
    return grpc::Status::OK;
  });
}

grpc::ServerUnaryReactor* Service::Despawn(grpc::CallbackServerContext* ctx, const guff::v1::DespawnRequest* req,
                                           guff::v1::DespawnReply*) {
  return on_io(ctx, "Despawn", [this, req](const Caller& caller) -> grpc::Status {
    grpc::Status s = p_.owners.check_control(p_.world, caller.token, req->id());
    if (!s.ok()) return s;
    p_.world.despawn(req->id());
    p_.owners.erase(req->id());
    return grpc::Status::OK;
  });
}

grpc::ServerUnaryReactor* Service::Command(grpc::CallbackServerContext* ctx, const guff::v1::CommandRequest* req,
                                           guff::v1::CommandReply* reply) {
  return on_io(ctx, "Command",
               [this, req, reply](const Caller& caller) -> grpc::Status { return command(caller, *req, *reply); });
}

grpc::Status Service::command(const Caller& caller, const guff::v1::CommandRequest& req,
                              guff::v1::CommandReply& reply) {
  if (grpc::Status s = check_command(req); !s.ok()) return s;
  world::World& world = p_.world;
  if (const auto id = controlled_character(req))
    if (grpc::Status s = p_.owners.check_control(world, caller.token, *id); !s.ok()) return s;
  if (const auto id = controlled_entity(req))
    if (grpc::Status s = p_.owners.check_entity(world, caller.token, *id); !s.ok()) return s;
  switch (req.command_case()) {
    case guff::v1::CommandRequest::kEvent: {
      const auto& c = req.event();
      if (!world.send_event(c.id(), c.event()))
        return grpc::Status(grpc::StatusCode::NOT_FOUND, "no event '" + c.event() + "' for this character's type");
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kForceState: {
      const auto& c = req.force_state();
      if (!world.force_state(c.id(), c.state()))
        return grpc::Status(grpc::StatusCode::NOT_FOUND, "no state '" + c.state() + "' in this character's type");
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kDamage: {
      const auto& c = req.damage();
      world.damage(c.id(), static_cast<int>(c.hits()));
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kMoveEntity: {
      const auto& c = req.move_entity();
      if (!world.move_entity(c.entity(), to_vec(c.position())))
        return grpc::Status(grpc::StatusCode::NOT_FOUND, "no entity " + std::to_string(c.entity()));
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kFire: {
      const auto& c = req.fire();
      world::Shot shot;
      shot.shooter = c.shooter();
      shot.origin = to_vec(c.origin());
      shot.direction = to_vec(c.direction());
      if (c.range() > 0.0f) shot.range = c.range();
      if (!world.fire(shot))
        return grpc::Status(grpc::StatusCode::NOT_FOUND, "no entity " + std::to_string(c.shooter()));
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kAddEntity: {
      const auto& c = req.add_entity();
      if (world.entities().size() >= limits::kMaxEntities)
        return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                            "at most " + std::to_string(limits::kMaxEntities) + " entities");
      const world::EntityId entity =
          world.add_entity(c.player() ? world::EntityKind::kPlayer : world::EntityKind::kEnemy, to_vec(c.position()));
      p_.owners.set_entity(entity, caller.token);
      reply.set_entity(entity);
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::COMMAND_NOT_SET: break;
  }
  return invalid("command is empty");  // check_command said so already
}

void Service::fill_snapshot(guff::v1::Snapshot& reply) {
  const world::World& world = p_.world;
  reply.set_tick(world.tick_count());
  reply.set_time(world.time());
  world.character_ids(ids_);
  for (world::CharacterId id : ids_) {
    const world::CharacterView v = world.view(id);
    guff::v1::CharacterSummary* c = reply.add_characters();
    c->set_id(id);
    c->set_type(v.type->name());
    c->set_state(std::string(v.state));
    c->set_sequence(std::string(v.sequence));
    c->set_frame(v.frame);
    c->set_life(v.life);
    set_vec(c->mutable_position(), v.world.translation);
    c->set_clock(v.clock);
  }
  for (const world::Entity& e : world.entities()) {
    guff::v1::EntitySummary* s = reply.add_entities();
    s->set_id(e.id);
    s->set_player(e.kind == world::EntityKind::kPlayer);
    set_vec(s->mutable_position(), e.position);
  }
  p_.shots.fill(reply);
}

grpc::ServerUnaryReactor* Service::GetSnapshot(grpc::CallbackServerContext* ctx,
                                               const guff::v1::GetSnapshotRequest* req, guff::v1::Snapshot* reply) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  Caller caller;
  if (!admit(ctx, "GetSnapshot", reactor, &caller)) return reactor;
  asio::post(p_.io, [this, ctx, reactor, req, reply, peer = ctx->peer(), client = caller.label()] {
    if (!req->include_binary()) {
      fill_snapshot(*reply);
      return finish(reactor, "GetSnapshot", peer, grpc::Status::OK);
    }
    // The binary: a rate-limited slot, the world copied here, encoded on the encoder's thread
    // (snapshot_download.h), the call finished from there.
    if (grpc::Status s = snapshot_rate_.take(client, std::chrono::steady_clock::now()); !s.ok())
      return finish(reactor, "GetSnapshot", peer, s);
    size_t slot = 0;
    // Cancelled only while the slot is held, which ends before the call is finished.
    if (grpc::Status s = snapshot_encoder_.take(
            p_.world, client, [ctx] { ctx->TryCancel(); }, &slot);
        !s.ok()) {
      snapshot_rate_.refund(client);
      return finish(reactor, "GetSnapshot", peer, s);
    }
    fill_snapshot(*reply);
    snapshot_encoder_.encode(slot, [this, reactor, reply, peer, slot](const SnapshotEncoder::Encoded* e) {
      grpc::Status status = grpc::Status::OK;
      if (e == nullptr) {
        status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down");
      } else {
        // The reply must fit the transport's message with the summaries; gRPC's own refusal
        // would say only "Sent message larger than max".
        const size_t reply_bytes = reply->ByteSizeLong() + e->bytes.size() + 16;
        if (reply_bytes > static_cast<size_t>(limits::kMaxMessageBytes))
          status = grpc::Status(
              grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("the snapshot with its binary would be {} bytes, over the reply limit of {} bytes: "
                          "download the binary in chunks with DownloadSnapshot (guff snapshot -o FILE), or "
                          "call GetSnapshot without include_binary",
                          reply_bytes, limits::kMaxMessageBytes));
        else reply->set_binary(reinterpret_cast<const char*>(e->bytes.data()), e->bytes.size());
      }
      if (!status.ok()) reply->Clear();
      snapshot_encoder_.release(slot);
      finish(reactor, "GetSnapshot", peer, status);
    });
  });
  return reactor;
}

grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* Service::download(grpc::CallbackServerContext* ctx,
                                                                     const guff::v1::DownloadSnapshotRequest* req) {
  Caller caller;
  if (grpc::Status auth = p_.auth.check(ctx, "DownloadSnapshot", &caller); !auth.ok())
    return new RefusedWriteReactor<guff::v1::SnapshotChunk>(auth);  // logged by the authenticator
  grpc::Status status = check_chunk_bytes(req->chunk_bytes());
  if (status.ok() && p_.stopping.load()) status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down");
  if (!status.ok()) return refuse_download(ctx, status);
  const uint32_t chunk = req->chunk_bytes() == 0 ? limits::kDefaultSnapshotChunkBytes : req->chunk_bytes();
  return start_download(ctx, DownloadParts{p_.io, p_.stopping, p_.world, snapshot_rate_, snapshot_encoder_, p_.log},
                        caller.label(), chunk);
}

grpc::ServerWriteReactor<guff::v1::SnapshotChunk>* Service::refuse_download(grpc::CallbackServerContext* ctx,
                                                                            const grpc::Status& status) {
  Caller caller;
  if (grpc::Status auth = p_.auth.check(ctx, "DownloadSnapshot", &caller); !auth.ok())
    return new RefusedWriteReactor<guff::v1::SnapshotChunk>(auth);
  p_.log.write(LogCategory::kRejected, spdlog::level::warn, "rejected DownloadSnapshot from {}: {} \"{}\"",
               printable(ctx->peer()), code_name(status.error_code()), printable(status.error_message()));
  return new RefusedWriteReactor<guff::v1::SnapshotChunk>(status);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Service::stream(grpc::CallbackServerContext* ctx) {
  Caller caller;
  grpc::Status auth = p_.auth.check(ctx, "Stream", &caller);
  if (!auth.ok()) return refused_stream(auth);  // logged by the authenticator
  return p_.streams.open(ctx, std::move(caller));
}

}  // namespace guff::server
