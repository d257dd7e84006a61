#include "guff_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <grpcpp/support/server_interceptor.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <future>
#include <mutex>
#include <sstream>
#include <thread>

#include "auth.h"
#include "director.h"
#include "guff/base/thread_pool.h"
#include "guff/world/world.h"
#include "guffd_config.h"
#include "http_server.h"
#include "late_ticks.h"
#include "log.h"
#include "publisher.h"
#include "server_limits.h"
#include "service.h"
#include "snapshot_writer.h"
#include "stream_registry.h"
#include "type_catalogue.h"

namespace guff::server {
namespace {

namespace asio = boost::asio;

int64_t unix_ns_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string read_text_file(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// "[1, 1000]" as the messages quote a range.
std::string range_text(const limits::Range& r) {
  auto number = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  return "[" + number(r.min) + ", " + number(r.max) + "]";
}

// The options GuffServer needs to run at all (guffd_config checks the same ranges, server_limits.h, on
// the flags and the file; this catches a ServerOptions built in code).
Result<bool> check_options(const ServerOptions& o) {
  if (!std::isfinite(o.tick_rate) || !limits::kTickRate.contains(o.tick_rate))
    return Error{"", 0, 0, "--tick-rate must be in " + range_text(limits::kTickRate)};
  if (!std::isfinite(o.max_fps) || !limits::kMaxFps.contains(o.max_fps))
    return Error{"", 0, 0, "--max-fps must be in " + range_text(limits::kMaxFps)};
  if (o.max_streams < limits::kMaxStreams.min) return Error{"", 0, 0, "--max-streams must be >= 1"};
  if (!o.http.empty() && o.http != "off") {
    const auto colon = o.http.rfind(':');
    const std::string port = colon == std::string::npos ? "" : o.http.substr(colon + 1);
    if (colon == 0 || port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
        std::stoi(port) > 65535)
      return Error{"", 0, 0, "--http must be HOST:PORT (port 0 picks one) or off, got '" + o.http + "'"};
  }
  if (!limits::kMaxCharacters.contains(o.max_characters))
    return Error{"", 0, 0, "--max-characters must be in " + range_text(limits::kMaxCharacters)};
  if (!std::isfinite(o.tick_budget_share) || !limits::kTickBudgetShare.contains(o.tick_budget_share))
    return Error{"", 0, 0, "--tick-budget-share must be in " + range_text(limits::kTickBudgetShare)};
  if (!std::isfinite(o.snapshot_every) || !limits::kSnapshotEvery.contains(o.snapshot_every))
    return Error{"", 0, 0, "--snapshot-every must be in " + range_text(limits::kSnapshotEvery)};
  if (o.snapshot_every > 0.0 && o.snapshot_out.empty()) return Error{"", 0, 0, "--snapshot-every needs --snapshot-out"};
  if (!std::isfinite(o.snapshot_download_seconds) ||
      !limits::kSnapshotDownloadSeconds.contains(o.snapshot_download_seconds))
    return Error{"", 0, 0, "--snapshot-download-seconds must be in " + range_text(limits::kSnapshotDownloadSeconds)};
  auto level = parse_log_level(o.log_level);
  if (!level.ok()) return Error{"", 0, 0, "--log-level " + level.error().message};
  return true;
}

// Takes gRPC's reflection plugin off a builder (it registers itself with every builder once
// linked, and answers without a token).
struct WithoutReflection final : grpc::ServerBuilderOption {
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    std::erase_if(*plugins, [](const auto& p) { return p->name() == "proto_server_reflection"; });
  }
};

// Counts the calls in progress: gRPC makes one interceptor per call and destroys it with the
// call's context, after the call is done. run() waits on the count before shutting gRPC down.
class CallCounter final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CallCounter(std::atomic<int>& live) : live_(live) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo*) override {
    return new Counted(live_);
  }

 private:
  struct Counted final : grpc::experimental::Interceptor {
    explicit Counted(std::atomic<int>& n) : live(n) { live.fetch_add(1, std::memory_order_relaxed); }
    ~Counted() override { live.fetch_sub(1, std::memory_order_release); }
    void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override { methods->Proceed(); }
    std::atomic<int>& live;
  };
  std::atomic<int>& live_;
};

}  // namespace

struct GuffServer::Impl {
  explicit Impl(ServerOptions o)
      : options(std::move(o)),
        log(parse_log_level(options.log_level).ok() ? *parse_log_level(options.log_level) : spdlog::level::info),
        timer(io),
        snapshot_timer(io),
        signals(io, SIGINT, SIGTERM),
        hangup(io, SIGHUP),
        pool(options.world_threads),
        world({}, &pool),
        auth(options.tokens, &log),
        owners(!options.tokens.empty()),
        streams(io, stopping, options.max_streams, options.max_fps, log),
        publisher(types, options.tick_rate, &pool),
        director(world, owners),
        service(ServiceParts{options, io, stopping, auth, owners, world, types, streams, stats, log, shots}) {}

  ServerOptions options;
  Log log;
  asio::io_context io;
  asio::steady_timer timer;
  asio::steady_timer snapshot_timer;  // --snapshot-every
  std::unique_ptr<SnapshotWriter> snapshots;
  std::shared_ptr<world::World::SnapshotCopy> snapshot_copy;  // reused; the writer's while it writes
  uint64_t snapshots_skipped = 0;
  asio::signal_set signals;
  asio::signal_set hangup;         // SIGHUP: reload the token file
  std::atomic<int> live_calls{0};  // CallCounter's (before `server`: it outlives every call)
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<HttpServer> http;  // the browsers' way in (after `server`: it calls it)
  std::thread io_thread;
  std::atomic<bool> stopping{false};
  std::mutex shutdown_mu;
  std::condition_variable shutdown_cv;
  bool shutdown_requested = false;

  // ---- owned by the io thread (the World contract) ----
  ThreadPool pool;  // the world ticks on it; the publisher encodes on it between ticks
  world::World world;
  Authenticator auth;  // immutable: any thread
  Ownership owners;
  TypeCatalogue types;  // immutable after start: any thread
  StreamRegistry streams;
  Publisher publisher;
  Director director;
  ServerStats stats;
  ShotHistory shots;  // GetSnapshot's recent shots (the viewer draws them)
  Service service;
  std::chrono::steady_clock::time_point next_tick;
  // One-second windows of the io thread's work; GetServerInfo reads the last complete one.
  double window_world = 0.0, window_fan_out = 0.0;
  uint64_t window_character_frames = 0;
  int window_ticks = 0;
  // Late ticks are logged at most once per 10 s of ticks, with the count since the last line.
  static constexpr double kLateLogSeconds = 10.0;
  LateTickReport late_report{static_cast<uint64_t>(kLateLogSeconds * options.tick_rate)};
  std::vector<guff::v1::StreamCost> costs;  // report_costs' scratch

  // ServerStats' costliest streams (by bytes) and per-format encode times, once a second.
  void report_costs() {
    constexpr size_t kTop = 8;
    const std::span<StreamDesc> descs = streams.refresh();
    const auto& reactors = streams.reactors();
    costs.clear();
    for (size_t i = 0; i < descs.size(); ++i) {
      const StreamSchedule& a = descs[i].schedule;
      guff::v1::StreamCost c;
      c.set_stream(reactors[i]->number());
      c.set_client(reactors[i]->client());
      c.set_format(descs[i].settings.format);
      c.set_fps(descs[i].settings.fps);
      c.set_characters(a.characters);
      c.set_frames(a.frames);
      c.set_skipped(a.skipped);
      c.set_drops(descs[i].drops);
      c.set_bytes(a.bytes);
      c.set_encode_ms(static_cast<double>(a.encode_ns) / 1e6);
      costs.push_back(std::move(c));
    }
    const size_t top = std::min(kTop, costs.size());
    std::partial_sort(costs.begin(), costs.begin() + static_cast<std::ptrdiff_t>(top), costs.end(),
                      [](const auto& a, const auto& b) { return a.bytes() > b.bytes(); });
    costs.resize(top);
    const FormatTimes t = publisher.format_times();
    std::lock_guard lock(stats.costs_mu);
    stats.costliest.swap(costs);
    stats.formats.clear();
    for (int f = 0; f < kPoseFormats; ++f) {
      if (t.encodings[f] == 0) continue;
      guff::v1::FormatCost c;
      c.set_format(static_cast<guff::v1::PoseFormat>(f));
      c.set_encodings(t.encodings[f]);
      c.set_encode_ms(static_cast<double>(t.encode_ns[f]) / 1e6);
      stats.formats.push_back(std::move(c));
    }
  }

  double dt() const { return 1.0 / options.tick_rate; }

  // The viewer's HTTP server for the gRPC server on `grpc_port` (ServerOptions::http), if on.
  Result<bool> start_http(int grpc_port) {
    const std::string& h = options.http;
    if (h == "off" || (h.empty() && !options.demo)) return true;
    HttpOptions http_options;
    const std::string& address = h.empty() ? options.listen : h;
    http_options.host = address.substr(0, address.rfind(':'));
    http_options.port = h.empty() ? std::min(grpc_port + 1, 65535) : std::stoi(address.substr(address.rfind(':') + 1));
    http_options.fall_back_to_any = h.empty();
    http_options.web_root = options.web_root.empty() ? default_web_root() : options.web_root;
    http_options.tls_cert = options.tls_cert;
    http_options.tls_key = options.tls_key;
    // The browsers' calls and streams are calls of this server, in-process (web_stream.h).
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(limits::kMaxMessageBytes);
    args.SetMaxSendMessageSize(limits::kMaxRequestBytes);
    http = std::make_unique<HttpServer>(std::move(http_options), server->InProcessChannel(args), log);
    auto port = http->start();
    if (!port.ok()) return port.error();
    return true;
  }

  // Reads options.token_file into the authenticator, logging what looks wrong in it. At start a
  // bad file is an error; on SIGHUP the tokens in use stay.
  Result<bool> load_tokens() {
    std::vector<std::string> warnings;
    auto read = read_token_file(options.token_file, &warnings);
    for (const std::string& w : warnings) log.write(LogCategory::kServer, spdlog::level::warn, "tokens: {}", w);
    if (!read.ok()) return read.error();
    auth.replace(*read);
    return true;
  }

  void wait_for_hangup() {
    hangup.async_wait([this](const boost::system::error_code& ec, int) {
      if (ec) return;
      if (options.token_file.empty()) {
        log.write(LogCategory::kServer, spdlog::level::info, "SIGHUP: no token file to reload");
      } else if (auto loaded = load_tokens(); !loaded.ok()) {
        log.write(LogCategory::kServer, spdlog::level::err, "SIGHUP: {}; the tokens in use stay",
                  loaded.error().to_string());
      } else {
        log.write(LogCategory::kServer, spdlog::level::info, "SIGHUP: tokens reloaded from {}", options.token_file);
      }
      wait_for_hangup();
    });
  }

  Result<bool> build_world() {
    auto loaded_types = types.load(world, options.type_files);
    if (!loaded_types.ok()) return loaded_types.error();
    if (!options.snapshot_in.empty()) {
      auto loaded = world.load_snapshot(options.snapshot_in);
      if (!loaded.ok()) return loaded.error();
      std::vector<world::CharacterId> ids;
      world.character_ids(ids);
      for (world::CharacterId id : ids) owners.set(id, "");
    }
    if (options.demo) {
      auto populated = director.populate(options.demo_soldiers);
      if (!populated.ok()) return populated.error();
    }
    return true;
  }

  // Every --snapshot-every seconds, between two ticks: copy the world (the tick thread's only
  // cost, logged with the write) and let the writer thread encode and write it.
  void schedule_snapshot() {
    snapshot_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(options.snapshot_every)));
    snapshot_timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec || stopping.load()) return;
      if (snapshots->idle()) {
        const auto t0 = std::chrono::steady_clock::now();
        world.copy_snapshot(snapshot_copy);
        const double copy_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        snapshots->submit(snapshot_copy, world.tick_count(), copy_ms);
      } else {
        ++snapshots_skipped;
        log.write(LogCategory::kServer, spdlog::level::warn,
                  "periodic snapshot skipped: the previous one is still being written ({} skipped so far)",
                  snapshots_skipped);
      }
      schedule_snapshot();
    });
  }

  void schedule_tick() {
    const auto period =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt()));
    next_tick += period;
    const auto now = std::chrono::steady_clock::now();
    if (next_tick + period < now) stats.late.fetch_add(1, std::memory_order_relaxed);
    // Behind by more than a few ticks (a stall): skip ahead instead of bursting.
    if (next_tick + std::chrono::milliseconds(100) < now) next_tick = now;
    timer.expires_at(next_tick);
    timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec || stopping.load()) return;
      tick();
      schedule_tick();
    });
  }

  // The admission figures GetServerInfo reports (world/tick_cost.h): the costliest type's
  // measured cost per character and what the estimate predicts for the characters now live.
  void store_cost() {
    const world::TickCostEstimator& cost = world.cost_estimate();
    double highest = 0.0, predicted = 0.0;
    for (size_t t = 0; t < world.types().size(); ++t) {
      highest = std::max(highest, cost.per_character_ns(t));
      predicted += static_cast<double>(world.num_characters(t)) * cost.estimate_ns(t);
    }
    stats.character_cost_us.store(highest * 1e-3, std::memory_order_relaxed);
    stats.predicted_world_ms.store(predicted * 1e-6, std::memory_order_relaxed);
  }

  // Once a second: a warning when ticks were late since the last one, at most every
  // kLateLogSeconds of ticks (the count covers the whole interval; GetServerInfo has the total).
  void report_late() {
    const auto due = late_report.check(stats.late.load(std::memory_order_relaxed), world.tick_count());
    if (!due) return;
    log_late_ticks(log, *due,
                   TickFigures{options.tick_rate, stats.world_ms.load(std::memory_order_relaxed),
                               stats.fan_out_ms.load(std::memory_order_relaxed), world.num_characters(),
                               streams.size()});
  }

  void tick() {
    using C = std::chrono::steady_clock;
    const auto t0 = C::now();
    if (options.demo) director.step();
    world.tick(dt());
    shots.record(world);
    // Before the frames go out: a client that has a frame of tick T then reads stats.tick >= T.
    stats.tick.store(world.tick_count(), std::memory_order_relaxed);
    stats.characters.store(static_cast<uint32_t>(world.num_characters()), std::memory_order_relaxed);
    store_cost();
    const auto t1 = C::now();
    PublishStats published;
    if (streams.size() > 0) published = publisher.publish(world, streams.refresh(), unix_ns_now(), streams);
    const auto t2 = C::now();
    window_world += std::chrono::duration<double, std::milli>(t1 - t0).count();
    window_fan_out += std::chrono::duration<double, std::milli>(t2 - t1).count();
    window_character_frames += published.character_frames;
    stats.character_frames.fetch_add(published.character_frames, std::memory_order_relaxed);
    stats.skips.fetch_add(published.skipped, std::memory_order_relaxed);
    if (++window_ticks >= static_cast<int>(options.tick_rate)) {
      stats.world_ms.store(window_world / window_ticks, std::memory_order_relaxed);
      stats.fan_out_ms.store(window_fan_out / window_ticks, std::memory_order_relaxed);
      stats.us_per_character_frame.store(window_character_frames > 0
                                             ? 1000.0 * window_fan_out / static_cast<double>(window_character_frames)
                                             : 0.0,
                                         std::memory_order_relaxed);
      report_costs();
      window_world = window_fan_out = 0.0;
      window_character_frames = 0;
      window_ticks = 0;
      log.report_suppressed();  // once a second
      report_late();
    }
    stats.streams.store(static_cast<uint32_t>(streams.size()), std::memory_order_relaxed);
    stats.encodes.store(publisher.encodes(), std::memory_order_relaxed);
  }
};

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
  if (auto checked = check_options(o); !checked.ok()) return checked.error();
  if (!o.token_file.empty()) {
    if (auto loaded = m.load_tokens(); !loaded.ok()) return loaded.error();
    m.owners.set_enforced(true);
  }
  auto built = m.build_world();
  if (!built.ok()) return built.error();
  // What GetServerInfo reports before the first tick: the loaded snapshot's (or demo's) world.
  m.stats.tick.store(m.world.tick_count(), std::memory_order_relaxed);
  m.stats.characters.store(static_cast<uint32_t>(m.world.num_characters()), std::memory_order_relaxed);
  for (uint32_t i = 0; i < static_cast<uint32_t>(m.types.list_types().types_size()); ++i) {
    const auto& name = m.types.list_types().types(static_cast<int>(i)).name();
    m.log.write(LogCategory::kServer, spdlog::level::info,
                "type {}: assets {} bytes, conversion error {:.3g}, built and measured in {:.1f} ms", name,
                m.types.assets_bytes(i), m.types.assets(name)->max_conversion_error(), m.types.assets_build_ms(i));
  }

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

  // Health answers anyone (probes carry no token). Reflection cannot check tokens, so only an
  // open server (no tokens) offers it; with tokens, clients use proto/guff/v1/guff.proto.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  if (m.auth.required()) builder.SetOption(std::make_unique<WithoutReflection>());
  int port = 0;
  builder.AddListeningPort(o.listen, creds, &port);
  builder.RegisterService(&m.service);
  builder.SetMaxReceiveMessageSize(limits::kMaxRequestBytes);
  builder.SetMaxSendMessageSize(limits::kMaxMessageBytes);
  // Transport memory is capped whatever the clients do (slow readers, floods of calls).
  grpc::ResourceQuota quota("guffd");
  quota.Resize(limits::kTransportMemoryBytes);
  builder.SetResourceQuota(quota);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> counters;
  counters.push_back(std::make_unique<CallCounter>(m.live_calls));
  builder.experimental().SetInterceptorCreators(std::move(counters));
  m.server = builder.BuildAndStart();
  if (!m.server || port == 0) return Error{"", 0, 0, "cannot listen on " + o.listen};
  if (auto* health = m.server->GetHealthCheckService()) {
    health->SetServingStatus(true);                  // "" : the server as a whole
    health->SetServingStatus("guff.v1.Guff", true);  // and the service by its full name
  }
  m.log.write(LogCategory::kServer, spdlog::level::info,
              "serving {}:{} (tick {} Hz, max {} fps, {} streams, {} threads, {} types, {} characters of at most {}, "
              "world share {} of the tick, tls {}, auth {})",
              o.listen.substr(0, o.listen.rfind(':')), port, o.tick_rate, o.max_fps, o.max_streams, m.pool.size(),
              m.world.types().size(), m.world.num_characters(), o.max_characters, o.tick_budget_share,
              creds && !o.tls_cert.empty() ? "on" : "off", m.auth.required() ? "on" : "off");

  if (!m.auth.required())
    m.log.write(LogCategory::kServer, spdlog::level::warn,
                "NO AUTHENTICATION (no tokens): anyone who can reach {}:{} may spawn, command and watch characters",
                o.listen.substr(0, o.listen.rfind(':')), port);

  if (auto http = m.start_http(port); !http.ok()) {
    m.http.reset();
    m.server->Shutdown(std::chrono::system_clock::now());
    m.server->Wait();
    return http.error();
  }

  m.signals.async_wait([this](const boost::system::error_code& ec, int signal) {
    if (ec) return;
    impl_->log.write(LogCategory::kServer, spdlog::level::info, "signal {}: shutting down", signal);
    request_shutdown();
  });
  m.wait_for_hangup();
  if (o.snapshot_every > 0.0) {
    m.snapshots = std::make_unique<SnapshotWriter>(o.snapshot_out, m.log);
    m.schedule_snapshot();
  }
  m.next_tick = std::chrono::steady_clock::now();
  m.late_report.start(m.world.tick_count());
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

std::string GuffServer::viewer_url() const { return impl_->http ? impl_->http->url() : std::string(); }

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
    m.hangup.cancel();
    m.snapshot_timer.cancel();
    if (m.snapshots) m.snapshots->stop();  // a periodic snapshot being written finishes first
    if (auto* health = m.server->GetHealthCheckService()) health->SetServingStatus(false);
    m.streams.finish_all(grpc::Status(grpc::StatusCode::UNAVAILABLE, "guffd is shutting down"));
    if (!m.options.snapshot_out.empty()) {
      auto saved = m.world.save_snapshot(m.options.snapshot_out);
      if (!saved.ok()) m.log.write(LogCategory::kServer, spdlog::level::err, "snapshot: {}", saved.error().to_string());
      else m.log.write(LogCategory::kServer, spdlog::level::info, "snapshot written to {}", m.options.snapshot_out);
    }
    streams_ended.set_value();
  });
  streams_ended.get_future().wait();
  if (m.http) m.http->stop();  // closes the browsers' sockets and ends their in-process calls
  // From this thread (neither the io thread, which posted calls may still need, nor a reaction).
  // gRPC's Shutdown(deadline) also waits for every connection to close, so one client that merely
  // stays connected would hold it to the deadline: wait (up to 3 s) for the calls in progress,
  // whose statuses are on their way (every stream was finished above), then shut down at once.
  const auto grace = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (m.live_calls.load(std::memory_order_acquire) > 0 && std::chrono::steady_clock::now() < grace)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  m.server->Shutdown(std::chrono::system_clock::now());
  m.server->Wait();
  m.io.stop();
  m.io_thread.join();
  m.log.report_suppressed();
  m.log.write(LogCategory::kServer, spdlog::level::info, "stopped");
  m.log.flush();
}

}  // namespace guff::server
