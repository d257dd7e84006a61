#include "guff/config/character_type.h"
#include "guff_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <future>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "guff/jobs/jobs.h"
#include "guff/rig/skeleton.h"
#include "guff/rig/mesh.h"
#include "guff/sample/soldier.h"
#include "guff/v1/guff.grpc.pb.h"
#include "guff/world/world.h"
#include "guff/wire/pose_codec.h"

namespace guff::server {
namespace {

namespace asio = boost::asio;
using guff::v1::PoseFormat;

constexpr size_t kMaxNameLength = 128;
constexpr size_t kMaxInterestIds = 4096;
constexpr double kMaxReportedFps = 1000.0;
constexpr float kMaxCoordinate = 1e7f;
constexpr uint32_t kMaxHits = 1000;
// Beyond the default 4 MiB: a frame of many skinned characters is large (docs/network.md).
constexpr int kMaxMessageBytes = 64 * 1024 * 1024;

int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool finite_coordinate(float v) { return std::isfinite(v) && std::fabs(v) <= kMaxCoordinate; }
bool valid_vec(const guff::v1::Vec3& v) {
  return finite_coordinate(v.x()) && finite_coordinate(v.y()) && finite_coordinate(v.z());
}
Vec3 to_vec(const guff::v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }
void set_vec(guff::v1::Vec3* out, const Vec3& v) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}
grpc::Status invalid(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

std::string read_text_file(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A frame and the arena that holds it (fan_out).
struct ArenaFrame {
  static google::protobuf::ArenaOptions options() {
    google::protobuf::ArenaOptions o;
    o.start_block_size = 16 << 10;
    o.max_block_size = 256 << 10;
    return o;
  }
  google::protobuf::Arena arena{options()};
};

// What a stream wants; replaced as a whole under the stream's mutex.
struct StreamSettings {
  double fps = 0.0;  // 0: nothing sent yet
  enum class Kind { kAll, kIds, kRadius } kind = Kind::kAll;
  std::vector<uint32_t> ids;
  Vec3 centre{0.0f};
  float radius = 0.0f;
  PoseFormat format = guff::v1::POSE_NONE;
};

// Checks a report against the current settings; fills `next` on success.
grpc::Status apply_report(const guff::v1::ClientReport& report, double max_fps, const StreamSettings& current,
                          StreamSettings& next) {
  next = current;
  const double fps = report.fps();
  if (!std::isfinite(fps) || fps < 0.0 || fps > kMaxReportedFps)
    return invalid("fps must be a finite number in (0, " + std::to_string(static_cast<int>(kMaxReportedFps)) +
                   "], got " + std::to_string(fps));
  if (fps > 0.0) next.fps = std::min(fps, max_fps);
  if (next.fps <= 0.0) return invalid("the first report must set fps > 0");
  if (!guff::v1::PoseFormat_IsValid(report.format()))
    return invalid("unknown format " + std::to_string(report.format()));
  next.format = report.format();
  if (report.has_interest()) {
    const auto& in = report.interest();
    switch (in.set_case()) {
      case guff::v1::Interest::kAll:
      case guff::v1::Interest::SET_NOT_SET:
        next.kind = StreamSettings::Kind::kAll;
        next.ids.clear();
        break;
      case guff::v1::Interest::kIds:
        if (static_cast<size_t>(in.ids().ids_size()) > kMaxInterestIds)
          return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                              "interest.ids has " + std::to_string(in.ids().ids_size()) + " ids; at most " +
                                  std::to_string(kMaxInterestIds));
        next.kind = StreamSettings::Kind::kIds;
        next.ids.assign(in.ids().ids().begin(), in.ids().ids().end());
        // A set: frames list the characters in ascending id order, each once.
        std::sort(next.ids.begin(), next.ids.end());
        next.ids.erase(std::unique(next.ids.begin(), next.ids.end()), next.ids.end());
        break;
      case guff::v1::Interest::kRadius:
        if (!valid_vec(in.radius().centre())) return invalid("interest.radius.centre must be finite");
        if (!finite_coordinate(in.radius().radius()) || in.radius().radius() <= 0.0f)
          return invalid("interest.radius.radius must be finite and > 0");
        next.kind = StreamSettings::Kind::kRadius;
        next.centre = to_vec(in.radius().centre());
        next.radius = in.radius().radius();
        next.ids.clear();
        break;
    }
  }
  return grpc::Status::OK;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// One Stream call. gRPC owns it until OnDone; `self_` keeps it alive until then and the io
// thread's registry holds another reference, so offer()/finish() from the io thread never touch a
// deleted object. All mutable state shared between threads is under mu_.
class StreamReactor : public grpc::ServerBidiReactor<guff::v1::ClientReport, guff::v1::Frame> {
 public:
  StreamReactor(GuffServer::Impl* server, std::string who) : server_(server), who_(std::move(who)) {}

  void begin(std::shared_ptr<StreamReactor> self) {
    self_ = std::move(self);
    StartSendInitialMetadata();
    StartRead(&report_);
  }

  // io thread: a new frame for this stream. Latest wins: a frame still pending is replaced.
  void offer(std::shared_ptr<const guff::v1::Frame> frame) {
    std::lock_guard lock(mu_);
    if (done_ || finishing_) return;
    if (!writing_) {
      writing_ = true;
      in_flight_ = std::move(frame);
      StartWrite(in_flight_.get());
    } else {
      if (pending_) drops_.fetch_add(1, std::memory_order_relaxed);
      pending_ = std::move(frame);
    }
  }

  // Any thread: ends the stream with `status` once the write in flight (if any) completes.
  void finish(grpc::Status status) {
    std::lock_guard lock(mu_);
    finish_locked(std::move(status));
  }

  StreamSettings settings() {
    std::lock_guard lock(mu_);
    return settings_;
  }
  uint64_t drops() const { return drops_.load(std::memory_order_relaxed); }

  // io-thread-only emission state.
  int64_t last_grid = -1;
  double last_fps = 0.0;

 private:
  void OnReadDone(bool ok) override;

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mu_);
    in_flight_.reset();
    writing_ = false;
    if (!ok) {  // the client went away or the server is cancelling the call
      pending_.reset();
      if (!finishing_) {
        finishing_ = true;
        final_status_ = grpc::Status::CANCELLED;
      }
      start_finish_locked();
      return;
    }
    if (finishing_) {
      start_finish_locked();
      return;
    }
    if (pending_) {
      writing_ = true;
      in_flight_ = std::move(pending_);
      StartWrite(in_flight_.get());
    }
  }

  void OnDone() override;
  void OnCancel() override {}

  void finish_locked(grpc::Status status) {
    if (finishing_ || done_) return;
    finishing_ = true;
    final_status_ = std::move(status);
    pending_.reset();
    if (!writing_) start_finish_locked();
  }
  void start_finish_locked() {
    if (finish_started_) return;
    finish_started_ = true;
    Finish(final_status_);
  }

  GuffServer::Impl* server_;
  std::string who_;
  guff::v1::ClientReport report_;  // only the read chain touches it (one read in flight)
  std::shared_ptr<StreamReactor> self_;

  std::mutex mu_;
  StreamSettings settings_;
  std::shared_ptr<const guff::v1::Frame> in_flight_;  // alive until OnWriteDone, as gRPC requires
  std::shared_ptr<const guff::v1::Frame> pending_;
  bool writing_ = false;
  bool finishing_ = false;
  bool finish_started_ = false;
  bool done_ = false;
  grpc::Status final_status_;
  std::atomic<uint64_t> drops_{0};
};

// ---------------------------------------------------------------------------------------------
struct GuffServer::Impl final : guff::v1::Guff::CallbackService {
  explicit Impl(ServerOptions o)
      : options(std::move(o)), timer(io), signals(io, SIGINT, SIGTERM), pool(options.world_threads),
        world({}, &pool) {}

  ServerOptions options;
  asio::io_context io;
  asio::steady_timer timer;
  asio::signal_set signals;
  std::unique_ptr<grpc::Server> server;
  std::thread io_thread;
  std::atomic<bool> stopping{false};
  std::atomic<int> active_streams{0};
  std::mutex shutdown_mu;
  std::condition_variable shutdown_cv;
  bool shutdown_requested = false;

  // ---- owned by the io thread (the World contract) ----
  ThreadPool pool;  // the world ticks on it; the fan-out encodes on it between ticks
  world::World world;
  std::unordered_map<world::CharacterId, std::string> owners;  // who spawned each character
  std::vector<std::shared_ptr<StreamReactor>> streams;
  std::chrono::steady_clock::time_point next_tick;
  std::vector<world::CharacterId> ids_scratch;
  // Per world thread: the buffers one encoding needs (fan_out encodes on every world thread).
  struct EncodeScratch {
    std::vector<Transform> local, model;
    std::vector<Vec3> vertices;
    world::SkinScratch skin;
    world::ObserveScratch observe;
  };
  std::vector<EncodeScratch> encode_scratch;
  // One fan-out's distinct encodings (id, format, observed clock) and the due streams' picks.
  struct EncodeJob {
    world::CharacterId id;
    PoseFormat format;
    double fps;
    bool own_pose;
    std::shared_ptr<const guff::v1::CharacterFrame> out;
  };
  struct DueStream {
    std::shared_ptr<StreamReactor> stream;
    uint64_t drops = 0;
    std::vector<size_t> picks;  // indices into jobs, in frame order
  };
  std::vector<EncodeJob> jobs;
  std::vector<DueStream> due;
  struct CacheKey {
    world::CharacterId id;
    int format;
    double fps;  // 0: the tick's own pose (shared by every rate whose grid falls on this tick)
    bool operator==(const CacheKey&) const = default;
  };
  struct CacheHash {
    size_t operator()(const CacheKey& k) const {
      return std::hash<uint64_t>()((static_cast<uint64_t>(k.id) << 8) ^ static_cast<uint64_t>(k.format)) ^
             std::hash<double>()(k.fps);
    }
  };
  std::unordered_map<CacheKey, size_t, CacheHash> cache;  // -> index into jobs
  uint64_t encodes = 0;
  // Load figures (written by the io thread, read by GetServerInfo on gRPC threads).
  double window_world = 0.0, window_fan_out = 0.0;
  int window_ticks = 0;
  std::atomic<double> stat_world_ms{0.0}, stat_fan_out_ms{0.0};
  std::atomic<uint64_t> stat_tick{0}, stat_late{0}, stat_encodes{0};
  std::atomic<uint32_t> stat_characters{0}, stat_streams{0};
  // Demo director.
  world::EntityId enemy = world::kNoId;
  std::mt19937 rng{7};
  double next_shot = 3.0;
  std::unordered_map<world::CharacterId, double> dead_since;

  // ---- immutable after start (read from any thread) ----
  guff::v1::ListTypesReply types_reply;
  std::unordered_map<const world::CharacterType*, uint32_t> type_index;
  std::vector<std::vector<Transform>> bind_local;  // per type index

  // ---- authentication ----
  // The caller's identity (its token; "" without authentication), or an error status.
  grpc::Status authenticate(const grpc::CallbackServerContext* ctx, std::string* who) const {
    who->clear();
    if (options.tokens.empty()) return grpc::Status::OK;
    const auto& md = ctx->client_metadata();
    const auto it = md.find("authorization");
    if (it == md.end())
      return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "missing 'authorization: Bearer <token>' metadata");
    const std::string value(it->second.data(), it->second.size());
    constexpr std::string_view kBearer = "Bearer ";
    if (value.compare(0, kBearer.size(), kBearer) != 0)
      return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "authorization must be 'Bearer <token>'");
    const std::string token = value.substr(kBearer.size());
    for (const std::string& t : options.tokens) {
      // Compare every byte so the time does not say how much of a guess was right.
      if (t.size() != token.size()) continue;
      unsigned diff = 0;
      for (size_t i = 0; i < t.size(); ++i) diff |= static_cast<unsigned>(t[i] ^ token[i]);
      if (diff == 0) {
        *who = token;
        return grpc::Status::OK;
      }
    }
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unknown token");
  }

  // Runs fn on the io thread and finishes the unary call with its status.
  template <typename Fn>
  grpc::ServerUnaryReactor* on_io(grpc::CallbackServerContext* ctx, Fn fn) {
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    std::string who;
    grpc::Status auth = authenticate(ctx, &who);
    if (!auth.ok()) {
      reactor->Finish(auth);
      return reactor;
    }
    if (stopping.load()) {
      reactor->Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
      return reactor;
    }
    asio::post(io, [reactor, who = std::move(who), fn = std::move(fn)]() mutable { reactor->Finish(fn(who)); });
    return reactor;
  }

  // The id's owner check (io thread).
  grpc::Status check_control(const std::string& who, world::CharacterId id) const {
    const auto it = owners.find(id);
    if (it == owners.end() || !world.contains(id))
      return grpc::Status(grpc::StatusCode::NOT_FOUND, "no character " + std::to_string(id));
    if (!options.tokens.empty() && it->second != who)
      return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                          "character " + std::to_string(id) + " was spawned by another client");
    return grpc::Status::OK;
  }

  // ---- RPCs ----
  grpc::ServerUnaryReactor* GetServerInfo(grpc::CallbackServerContext* ctx, const guff::v1::GetServerInfoRequest*,
                                          guff::v1::ServerInfo* reply) override {
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    std::string who;
    grpc::Status auth = authenticate(ctx, &who);
    if (auth.ok()) {
      reply->set_version("0.1.0");
      reply->set_tick_rate_hz(static_cast<uint32_t>(std::lround(options.tick_rate)));
      reply->set_max_fps(options.max_fps);
      reply->set_max_streams(static_cast<uint32_t>(options.max_streams));
      reply->set_auth_required(!options.tokens.empty());
      guff::v1::ServerStats* st = reply->mutable_stats();
      st->set_tick(stat_tick.load(std::memory_order_relaxed));
      st->set_characters(stat_characters.load(std::memory_order_relaxed));
      st->set_streams(stat_streams.load(std::memory_order_relaxed));
      st->set_tick_budget_ms(1000.0 / options.tick_rate);
      st->set_world_ms(stat_world_ms.load(std::memory_order_relaxed));
      st->set_fan_out_ms(stat_fan_out_ms.load(std::memory_order_relaxed));
      st->set_late_ticks(stat_late.load(std::memory_order_relaxed));
      st->set_encodes(stat_encodes.load(std::memory_order_relaxed));
    }
    reactor->Finish(auth);
    return reactor;
  }

  grpc::ServerUnaryReactor* ListTypes(grpc::CallbackServerContext* ctx, const guff::v1::ListTypesRequest*,
                                      guff::v1::ListTypesReply* reply) override {
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    std::string who;
    grpc::Status auth = authenticate(ctx, &who);
    if (auth.ok()) *reply = types_reply;
    reactor->Finish(auth);
    return reactor;
  }

  grpc::ServerUnaryReactor* Spawn(grpc::CallbackServerContext* ctx, const guff::v1::SpawnRequest* req,
                                  guff::v1::SpawnReply* reply) override {
    return on_io(ctx, [this, req, reply](const std::string& who) -> grpc::Status {
      if (req->type().empty() || req->type().size() > kMaxNameLength)
        return invalid("type must be 1.." + std::to_string(kMaxNameLength) + " characters");
      if (req->state().size() > kMaxNameLength) return invalid("state name too long");
      if (!valid_vec(req->position())) return invalid("position must be finite (|x| <= 1e7)");
      if (!std::isfinite(req->heading()) || std::fabs(req->heading()) > 1000.0f)
        return invalid("heading must be a finite angle in radians");
      if (world.find_type(req->type()) == nullptr)
        return grpc::Status(grpc::StatusCode::NOT_FOUND, "no character type '" + req->type() + "'");
      if (world.num_characters() >= static_cast<size_t>(options.max_characters))
        return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                            "the world holds its maximum of " + std::to_string(options.max_characters) + " characters");
      world::SpawnParams params;
      params.position = to_vec(req->position());
      params.heading = req->heading();
      params.state = req->state();
      auto id = world.spawn(req->type(), params);
      if (!id.ok()) return invalid(id.error().to_string());
      owners[*id] = who;
      reply->set_id(*id);
      return grpc::Status::OK;
    });
  }

  grpc::ServerUnaryReactor* Despawn(grpc::CallbackServerContext* ctx, const guff::v1::DespawnRequest* req,
                                    guff::v1::DespawnReply*) override {
    return on_io(ctx, [this, req](const std::string& who) -> grpc::Status {
      grpc::Status s = check_control(who, req->id());
      if (!s.ok()) return s;
      world.despawn(req->id());
      owners.erase(req->id());
      return grpc::Status::OK;
    });
  }

  grpc::ServerUnaryReactor* Command(grpc::CallbackServerContext* ctx, const guff::v1::CommandRequest* req,
                                    guff::v1::CommandReply* reply) override {
    return on_io(ctx, [this, req, reply](const std::string& who) -> grpc::Status {
      return command(who, *req, *reply);
    });
  }

  grpc::Status command(const std::string& who, const guff::v1::CommandRequest& req, guff::v1::CommandReply& reply) {
    switch (req.command_case()) {
      case guff::v1::CommandRequest::kEvent: {
        const auto& c = req.event();
        if (c.event().empty() || c.event().size() > kMaxNameLength) return invalid("event name must be 1..128 characters");
        grpc::Status s = check_control(who, c.id());
        if (!s.ok()) return s;
        if (!world.send_event(c.id(), c.event()))
          return grpc::Status(grpc::StatusCode::NOT_FOUND, "no event '" + c.event() + "' for this character's type");
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::kForceState: {
        const auto& c = req.force_state();
        if (c.state().empty() || c.state().size() > kMaxNameLength) return invalid("state name must be 1..128 characters");
        grpc::Status s = check_control(who, c.id());
        if (!s.ok()) return s;
        if (!world.force_state(c.id(), c.state()))
          return grpc::Status(grpc::StatusCode::NOT_FOUND, "no state '" + c.state() + "' in this character's type");
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::kDamage: {
        const auto& c = req.damage();
        if (c.hits() == 0 || c.hits() > kMaxHits) return invalid("hits must be in 1..1000");
        grpc::Status s = check_control(who, c.id());
        if (!s.ok()) return s;
        world.damage(c.id(), static_cast<int>(c.hits()));
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::kMoveEntity: {
        const auto& c = req.move_entity();
        if (!valid_vec(c.position())) return invalid("position must be finite (|x| <= 1e7)");
        if (!world.move_entity(c.entity(), to_vec(c.position())))
          return grpc::Status(grpc::StatusCode::NOT_FOUND, "no entity " + std::to_string(c.entity()));
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::kFire: {
        const auto& c = req.fire();
        if (!valid_vec(c.origin()) || !valid_vec(c.direction())) return invalid("origin and direction must be finite");
        if (!std::isfinite(c.range()) || c.range() < 0.0f) return invalid("range must be finite and >= 0 (0: unlimited)");
        world::Shot shot;
        shot.shooter = c.shooter();
        shot.origin = to_vec(c.origin());
        shot.direction = to_vec(c.direction());
        if (c.range() > 0.0f) shot.range = c.range();
        if (!world.fire(shot)) return grpc::Status(grpc::StatusCode::NOT_FOUND, "no entity " + std::to_string(c.shooter()));
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::kAddEntity: {
        const auto& c = req.add_entity();
        if (!valid_vec(c.position())) return invalid("position must be finite (|x| <= 1e7)");
        if (world.entities().size() >= 1024)
          return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "at most 1024 entities");
        reply.set_entity(world.add_entity(c.player() ? world::EntityKind::kPlayer : world::EntityKind::kEnemy,
                                          to_vec(c.position())));
        return grpc::Status::OK;
      }
      case guff::v1::CommandRequest::COMMAND_NOT_SET:
        break;
    }
    return invalid("command is empty");
  }

  grpc::ServerUnaryReactor* GetSnapshot(grpc::CallbackServerContext* ctx, const guff::v1::GetSnapshotRequest* req,
                                        guff::v1::Snapshot* reply) override {
    return on_io(ctx, [this, req, reply](const std::string&) -> grpc::Status {
      reply->set_tick(world.tick_count());
      reply->set_time(world.time());
      world.character_ids(ids_scratch);
      for (world::CharacterId id : ids_scratch) {
        const world::CharacterView v = world.view(id);
        guff::v1::CharacterSummary* c = reply->add_characters();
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
        guff::v1::EntitySummary* s = reply->add_entities();
        s->set_id(e.id);
        s->set_player(e.kind == world::EntityKind::kPlayer);
        set_vec(s->mutable_position(), e.position);
      }
      if (req->include_binary()) {
        const std::vector<uint8_t> bytes = world.save_snapshot_bytes();
        reply->set_binary(std::string(bytes.begin(), bytes.end()));
      }
      return grpc::Status::OK;
    });
  }

  grpc::ServerBidiReactor<guff::v1::ClientReport, guff::v1::Frame>* Stream(grpc::CallbackServerContext* ctx) override {
    std::string who;
    grpc::Status auth = authenticate(ctx, &who);
    if (auth.ok() && stopping.load()) auth = grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down");
    if (auth.ok() && active_streams.fetch_add(1) >= options.max_streams) {
      active_streams.fetch_sub(1);
      auth = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                          "the server serves at most " + std::to_string(options.max_streams) + " streams");
    }
    if (!auth.ok()) {
      // A reactor that only finishes: gRPC still needs one to deliver the status.
      struct Rejected : grpc::ServerBidiReactor<guff::v1::ClientReport, guff::v1::Frame> {
        explicit Rejected(const grpc::Status& s) { Finish(s); }
        void OnDone() override { delete this; }
      };
      return new Rejected(auth);
    }
    auto reactor = std::make_shared<StreamReactor>(this, who);
    reactor->begin(reactor);
    asio::post(io, [this, reactor] {
      if (stopping.load()) {
        reactor->finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
        return;
      }
      streams.push_back(reactor);
    });
    return reactor.get();
  }

  void stream_done(StreamReactor* r) {
    active_streams.fetch_sub(1);
    asio::post(io, [this, r] {
      for (size_t i = 0; i < streams.size(); ++i) {
        if (streams[i].get() == r) {
          streams[i] = std::move(streams.back());
          streams.pop_back();
          break;
        }
      }
    });
  }

  // ---- the tick (io thread) ----
  double dt() const { return 1.0 / options.tick_rate; }

  void schedule_tick() {
    next_tick += std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt()));
    const auto now = std::chrono::steady_clock::now();
    if (next_tick + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt())) < now)
      stat_late.fetch_add(1, std::memory_order_relaxed);
    // Behind by more than a few ticks (a stall): skip ahead instead of bursting.
    if (next_tick + std::chrono::milliseconds(100) < now) next_tick = now;
    timer.expires_at(next_tick);
    timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec || stopping.load()) return;
      tick();
      schedule_tick();
    });
  }

  void tick() {
    using C = std::chrono::steady_clock;
    const auto t0 = C::now();
    if (options.demo) direct_demo();
    world.tick(dt());
    const auto t1 = C::now();
    fan_out();
    const auto t2 = C::now();
    // One-second windows of the io thread's work; GetServerInfo reads the last complete one.
    window_world += std::chrono::duration<double, std::milli>(t1 - t0).count();
    window_fan_out += std::chrono::duration<double, std::milli>(t2 - t1).count();
    if (++window_ticks >= static_cast<int>(options.tick_rate)) {
      stat_world_ms.store(window_world / window_ticks, std::memory_order_relaxed);
      stat_fan_out_ms.store(window_fan_out / window_ticks, std::memory_order_relaxed);
      window_world = window_fan_out = 0.0;
      window_ticks = 0;
    }
    stat_tick.store(world.tick_count(), std::memory_order_relaxed);
    stat_characters.store(static_cast<uint32_t>(world.num_characters()), std::memory_order_relaxed);
    stat_streams.store(static_cast<uint32_t>(streams.size()), std::memory_order_relaxed);
    stat_encodes.store(encodes, std::memory_order_relaxed);
  }

  void direct_demo() {
    const double t = world.time();
    // The enemy wanders a slow figure of eight through the soldiers' square, so they detect it,
    // raise their rifles and lose it again.
    const float x = static_cast<float>(600.0 * std::sin(t * 0.11));
    const float y = static_cast<float>(450.0 * std::sin(t * 0.22));
    world.move_entity(enemy, Vec3(x, y, 40.0f));
    world.character_ids(ids_scratch);
    if (t >= next_shot && !ids_scratch.empty()) {
      next_shot = t + 2.0 + std::uniform_real_distribution<double>(0.0, 3.0)(rng);
      const world::CharacterId target = ids_scratch[rng() % ids_scratch.size()];
      const world::CharacterView v = world.view(target);
      const Vec3 origin(x, y, 40.0f);
      world::Shot shot;
      shot.shooter = enemy;
      shot.origin = origin;
      shot.direction = v.world.translation + Vec3(0.0f, 0.0f, 40.0f) - origin;
      world.fire(shot);
    }
    // The dead lie still for a while, then a new soldier takes their place.
    for (world::CharacterId id : ids_scratch) {
      const world::CharacterView v = world.view(id);
      if (v.state != "death") continue;
      auto [it, fresh] = dead_since.try_emplace(id, t);
      if (!fresh && t - it->second > 6.0) {
        const Vec3 p = v.world.translation;
        const float heading = net::heading_of(v.world.rotation);
        const std::string owner = owners[id];
        world.despawn(id);
        owners.erase(id);
        dead_since.erase(it);
        world::SpawnParams params;
        params.position = p;
        params.heading = heading;
        params.state = "patrol";
        auto fresh_id = world.spawn("soldier", params);
        if (fresh_id.ok()) owners[*fresh_id] = owner;
      }
    }
  }

  bool wants(const StreamSettings& s, const world::CharacterView& v) const {
    switch (s.kind) {
      case StreamSettings::Kind::kAll: return true;
      case StreamSettings::Kind::kIds: return std::binary_search(s.ids.begin(), s.ids.end(), v.id);
      case StreamSettings::Kind::kRadius: {
        const Vec3 d = v.world.translation - s.centre;
        return glm::dot(d, d) <= s.radius * s.radius;
      }
    }
    return false;
  }

  // Where an observer at `fps` sees the character: its own tick pose (the usual case: the
  // observer's grid falls on this tick) or an earlier one (ARCHITECTURE.md: a = min(1, fps / fps_ref)).
  static bool sees_own_pose(const world::CharacterView& v, double fps) {
    const double a = std::min(1.0, fps / v.type->fps_ref());
    const double grid_clock = std::floor(v.clock * a + 1e-6) / a;
    return a >= 1.0 || v.clock - grid_clock < 1e-6;
  }

  // One character's frame for one format as a client at `fps` samples it. Thread-safe for jobs
  // whose pose is the tick's own or that carry no pose (World reads only, per-thread scratch);
  // the others sample the world's observer (World::sample_observed) and run on the io thread.
  std::shared_ptr<const guff::v1::CharacterFrame> encode(const EncodeJob& job, EncodeScratch& scratch) const {
    const world::CharacterView v = world.view(job.id);
    const PoseFormat format = job.format;
    const double fps = job.fps;
    const bool own_pose = job.own_pose;
    auto out = std::make_shared<guff::v1::CharacterFrame>();
    const uint32_t type = type_index.at(v.type);
    out->set_id(v.id);
    out->set_type_index(type);
    out->set_state_index(static_cast<uint32_t>(std::max(0, v.type->fsm().find_state(v.state))));
    out->set_sequence_index(static_cast<uint32_t>(std::max(0, v.type->find_sequence(v.sequence))));
    out->set_following_index(v.following.empty() ? -1 : v.type->find_sequence(v.following));
    out->set_blend_weight(v.blend_weight);
    set_vec(out->mutable_position(), v.world.translation);
    out->set_heading(net::heading_of(v.world.rotation));
    out->set_format(format);
    std::span<const Transform> local = v.local, model = v.model;
    double clock = v.clock;
    if (!own_pose) {
      const double a = std::min(1.0, fps / v.type->fps_ref());
      clock = std::floor(v.clock * a + 1e-6) / a;
    }
    if (!own_pose && format != guff::v1::POSE_NONE && format != guff::v1::POSE_VERTICES_F32 &&
        format != guff::v1::POSE_VERTICES_Q16) {
      const size_t joints = static_cast<size_t>(v.type->num_joints());
      scratch.local.resize(joints);
      scratch.model.resize(joints);
      world::ObservedInfo info;
      if (world.sample_observed(v.id, fps, scratch.observe, scratch.local, scratch.model, &info)) {
        local = scratch.local;
        model = scratch.model;
        clock = info.clock;
      }
    }
    out->set_clock(clock);
    out->set_frame(std::max(0.0, v.frame - (v.clock - clock)));
    std::string* pose = out->mutable_pose();
    switch (format) {
      case guff::v1::POSE_LOCAL_F32: net::encode_joints_f32(local, *pose); break;
      case guff::v1::POSE_MODEL_F32: net::encode_joints_f32(model, *pose); break;
      case guff::v1::POSE_JOINTS_QUANTIZED: net::encode_joints_quantized(local, bind_local[type], *pose); break;
      case guff::v1::POSE_VERTICES_F32:
      case guff::v1::POSE_VERTICES_Q16: {
        // World::skin honours a transition's per-vertex cross-fade (both sides skinned, lerped)
        // and samples the observer's clock itself (thread-safe: caller scratch only).
        const Mesh* mesh = v.type->mesh();
        if (mesh == nullptr) break;
        scratch.vertices.resize(static_cast<size_t>(mesh->num_vertices()));
        if (!world.skin(v.id, own_pose ? 0.0 : fps, scratch.vertices, scratch.skin)) break;
        if (format == guff::v1::POSE_VERTICES_F32) net::encode_vertices_f32(scratch.vertices, *pose);
        else net::encode_vertices_q16(scratch.vertices, *pose);
        break;
      }
      default: break;
    }
    return out;
  }

  // fn(thread_index, thread_count) once on every world thread (the io thread is index 0).
  template <class F>
  void on_world_threads(F&& fn) {
    struct Ctx {
      F* fn;
      int threads;
    } ctx{&fn, pool.size()};
    pool.run_each([](int t, void* p) { (*static_cast<Ctx*>(p)->fn)(t, static_cast<Ctx*>(p)->threads); },
                             &ctx);
  }

  // After each tick: which streams are due, which distinct encodings they need (each character
  // once per format and observed clock, shared by every stream — encode once, fan out), then the
  // encodings and the per-stream frames in parallel on the world's threads.
  void fan_out() {
    if (streams.empty()) return;
    cache.clear();
    jobs.clear();
    due.clear();
    const double t = world.time();
    const int64_t sampled = unix_ns_now();
    world.character_ids(ids_scratch);
    for (const std::shared_ptr<StreamReactor>& s : streams) {
      const StreamSettings settings = s->settings();
      if (settings.fps <= 0.0) continue;
      // A stream is due when its own frame grid advances; a new rate restarts the grid now, so
      // it takes effect within one of its frames.
      const int64_t grid = static_cast<int64_t>(std::floor(t * settings.fps + 1e-6));
      if (settings.fps != s->last_fps) {
        s->last_fps = settings.fps;
        s->last_grid = grid - 1;
      }
      if (grid <= s->last_grid) continue;
      s->last_grid = grid;
      DueStream d{s, s->drops(), {}};
      // An id list is looked up id by id (a client watching 50 of 10,000 characters costs 50
      // lookups, not 10,000 comparisons); all and radius walk the world in update order.
      const std::vector<world::CharacterId>& candidates =
          settings.kind == StreamSettings::Kind::kIds ? settings.ids : ids_scratch;
      for (world::CharacterId id : candidates) {
        const world::CharacterView v = world.view(id);
        if (v.type == nullptr || !wants(settings, v)) continue;
        const bool own = sees_own_pose(v, settings.fps);
        const CacheKey key{id, static_cast<int>(settings.format), own ? 0.0 : settings.fps};
        const auto [it, fresh] = cache.try_emplace(key, jobs.size());
        if (fresh) jobs.push_back(EncodeJob{id, settings.format, settings.fps, own, nullptr});
        d.picks.push_back(it->second);
      }
      due.push_back(std::move(d));
    }
    if (due.empty()) return;
    encodes += jobs.size();
    if (encode_scratch.size() < static_cast<size_t>(world.threads()))
      encode_scratch.resize(static_cast<size_t>(world.threads()));
    // Joint poses of an earlier observed clock use the world's observer: io thread only.
    for (EncodeJob& job : jobs)
      if (!job.own_pose && job.format != guff::v1::POSE_NONE && job.format != guff::v1::POSE_VERTICES_F32 &&
          job.format != guff::v1::POSE_VERTICES_Q16)
        job.out = encode(job, encode_scratch[0]);
    const uint64_t tick_count = world.tick_count();
    on_world_threads([&](int thread, int threads) {
      for (size_t i = static_cast<size_t>(thread); i < jobs.size(); i += static_cast<size_t>(threads))
        if (!jobs[i].out) jobs[i].out = encode(jobs[i], encode_scratch[static_cast<size_t>(thread)]);
    });
    on_world_threads([&](int thread, int threads) {
      for (size_t k = static_cast<size_t>(thread); k < due.size(); k += static_cast<size_t>(threads)) {
        DueStream& d = due[k];
        // Each stream's frame lives in an arena of its own: one allocation for the frame and the
        // copies of its characters instead of a few per character, and one free when the write
        // is done (the shared_ptr aliases the arena's holder).
        auto holder = std::make_shared<ArenaFrame>();
        guff::v1::Frame* frame = google::protobuf::Arena::CreateMessage<guff::v1::Frame>(&holder->arena);
        frame->set_tick(tick_count);
        frame->set_server_time(t);
        frame->set_sampled_unix_ns(sampled);
        frame->set_drops(d.drops);
        frame->mutable_characters()->Reserve(static_cast<int>(d.picks.size()));
        for (size_t pick : d.picks) *frame->add_characters() = *jobs[pick].out;
        d.stream->offer(std::shared_ptr<const guff::v1::Frame>(std::move(holder), frame));
      }
    });
  }

  // ---- setup ----
  Result<bool> build_world() {
    auto soldier = config::sample_character_type(sample::make_soldier());
    if (!soldier.ok()) return soldier.error();
    auto added = world.add_type(*soldier);
    if (!added.ok()) return added.error();
    for (const std::string& path : options.type_files) {
      auto type = config::load_character_type(path);
      if (!type.ok()) return type.error();
      auto ok = world.add_type(*type);
      if (!ok.ok()) return Error{path, 0, 0, ok.error().message + " (type \"" + (*type)->name() + "\")"};
    }
    for (const auto& type : world.types()) {
      const uint32_t index = static_cast<uint32_t>(types_reply.types_size());
      type_index[type.get()] = index;
      guff::v1::CharacterTypeInfo* info = types_reply.add_types();
      info->set_name(type->name());
      info->set_fps_ref(type->fps_ref());
      const Skeleton& sk = type->skeleton();
      for (int j = 0; j < sk.num_joints(); ++j) {
        info->add_joint_names(sk.names()[static_cast<size_t>(j)]);
        info->add_parents(sk.parents()[static_cast<size_t>(j)]);
        const Transform& b = sk.bind_local()[static_cast<size_t>(j)];
        for (float f : {b.translation.x, b.translation.y, b.translation.z, b.rotation.x, b.rotation.y, b.rotation.z,
                        b.rotation.w})
          info->add_bind_local(f);
      }
      bind_local.emplace_back(sk.bind_local().begin(), sk.bind_local().end());
      for (const behaviour::StateDef& s : type->fsm().states()) info->add_states(s.name);
      for (const playback::Sequence& s : type->sequences()) info->add_sequences(s.name());
      info->set_num_vertices(type->mesh() ? static_cast<uint32_t>(type->mesh()->num_vertices()) : 0u);
    }
    if (!options.snapshot_in.empty()) {
      auto loaded = world.load_snapshot(options.snapshot_in);
      if (!loaded.ok()) return loaded.error();
      world.character_ids(ids_scratch);
      for (world::CharacterId id : ids_scratch) owners[id] = "";
    }
    if (options.demo) {
      // A dozen soldiers on a grid, facing different ways, half of them patrolling.
      for (int i = 0; i < options.demo_soldiers; ++i) {
        world::SpawnParams p;
        p.position = Vec3(static_cast<float>((i % 4) * 250 - 375), static_cast<float>((i / 4) * 250 - 250), 0.0f);
        p.heading = static_cast<float>(i) * 0.9f;
        p.state = (i % 2 == 0) ? "patrol" : "idle";
        auto id = world.spawn("soldier", p);
        if (!id.ok()) return id.error();
        owners[*id] = "";
      }
      enemy = world.add_entity(world::EntityKind::kEnemy, Vec3(900.0f, 0.0f, 40.0f));
    }
    return true;
  }
};

void StreamReactor::OnReadDone(bool ok) {
  if (!ok) {
    // The client closed its side (WritesDone) or left: the stream ends.
    finish(grpc::Status::OK);
    return;
  }
  StreamSettings next;
  grpc::Status s;
  {
    std::lock_guard lock(mu_);
    s = apply_report(report_, server_->options.max_fps, settings_, next);
    if (s.ok()) settings_ = std::move(next);
  }
  if (!s.ok()) {
    finish(s);
    return;
  }
  StartRead(&report_);
}

void StreamReactor::OnDone() {
  {
    std::lock_guard lock(mu_);
    done_ = true;
    in_flight_.reset();
    pending_.reset();
  }
  server_->stream_done(this);
  self_.reset();  // may delete this; nothing may follow
}

// ---------------------------------------------------------------------------------------------
GuffServer::GuffServer(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

GuffServer::~GuffServer() {
  if (impl_->io_thread.joinable()) {
    request_shutdown();
    run();
  }
}

Result<int> GuffServer::start() {
  Impl& m = *impl_;
  const ServerOptions& o = m.options;
  if (!std::isfinite(o.tick_rate) || o.tick_rate < 1.0 || o.tick_rate > 1000.0)
    return Error{"", 0, 0, "--tick-rate must be in [1, 1000]"};
  if (!std::isfinite(o.max_fps) || o.max_fps < 1.0 || o.max_fps > kMaxReportedFps)
    return Error{"", 0, 0, "--max-fps must be in [1, 1000]"};
  if (o.max_streams < 1) return Error{"", 0, 0, "--max-streams must be >= 1"};
  auto built = m.build_world();
  if (!built.ok()) return built.error();

  std::shared_ptr<grpc::ServerCredentials> creds;
  if (!o.tls_cert.empty() || !o.tls_key.empty()) {
    if (o.tls_cert.empty() || o.tls_key.empty()) return Error{"", 0, 0, "--tls-cert and --tls-key go together"};
    bool ok_cert = false, ok_key = false;
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({read_text_file(o.tls_key, &ok_key), read_text_file(o.tls_cert, &ok_cert)});
    if (!ok_cert) return Error{o.tls_cert, 0, 0, "cannot read the TLS certificate"};
    if (!ok_key) return Error{o.tls_key, 0, 0, "cannot read the TLS key"};
    creds = grpc::SslServerCredentials(ssl);
  } else {
    creds = grpc::InsecureServerCredentials();
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(o.listen, creds, &port);
  builder.RegisterService(&m);
  builder.SetMaxReceiveMessageSize(1024 * 1024);  // requests are small; a huge one is hostile
  builder.SetMaxSendMessageSize(kMaxMessageBytes);
  // Transport memory is capped whatever the clients do (slow readers, floods of calls).
  grpc::ResourceQuota quota("guffd");
  quota.Resize(512u * 1024u * 1024u);
  builder.SetResourceQuota(quota);
  m.server = builder.BuildAndStart();
  if (!m.server || port == 0) return Error{"", 0, 0, "cannot listen on " + o.listen};
  if (auto* health = m.server->GetHealthCheckService()) health->SetServingStatus(true);

  m.signals.async_wait([this](const boost::system::error_code& ec, int) {
    if (!ec) request_shutdown();
  });
  m.next_tick = std::chrono::steady_clock::now();
  m.schedule_tick();
  m.io_thread = std::thread([&m] {
    auto guard = asio::make_work_guard(m.io);
    m.io.run();
  });
  return port;
}

void GuffServer::request_shutdown() {
  std::lock_guard lock(impl_->shutdown_mu);
  impl_->shutdown_requested = true;
  impl_->shutdown_cv.notify_all();
}

void GuffServer::run() {
  Impl& m = *impl_;
  {
    std::unique_lock lock(m.shutdown_mu);
    m.shutdown_cv.wait(lock, [&] { return m.shutdown_requested; });
  }
  if (!m.io_thread.joinable()) return;
  // On the io thread: stop ticking, end every stream with a status, write the snapshot.
  std::promise<void> streams_ended;
  asio::post(m.io, [&m, &streams_ended] {
    m.stopping.store(true);
    m.timer.cancel();
    m.signals.cancel();
    if (auto* health = m.server->GetHealthCheckService()) health->SetServingStatus(false);
    for (const auto& s : m.streams) s->finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
    if (!m.options.snapshot_out.empty()) {
      auto saved = m.world.save_snapshot(m.options.snapshot_out);
      if (!saved.ok()) std::fprintf(stderr, "guffd: snapshot: %s\n", saved.error().to_string().c_str());
    }
    streams_ended.set_value();
  });
  streams_ended.get_future().wait();
  // From this thread (neither the io thread, which posted calls may still need, nor a reaction).
  m.server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(3));
  m.server->Wait();
  m.io.stop();
  m.io_thread.join();
}

}  // namespace guff::server
