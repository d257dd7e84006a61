// guff spawn|despawn|event|snapshot|watch|load: the online subcommands, thin gRPC clients of guffd.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "args.h"
#include "commands.h"
#include "guff/base/json.h"
#include "guff/v1/guff.grpc.pb.h"
#include "online_common.h"

namespace guff::cli {
namespace {

using Clock = std::chrono::steady_clock;

const char* format_label(guff::v1::PoseFormat f) {
  switch (f) {
    case guff::v1::POSE_LOCAL_F32: return "local";
    case guff::v1::POSE_MODEL_F32: return "model";
    case guff::v1::POSE_JOINTS_QUANTIZED: return "quantized";
    case guff::v1::POSE_VERTICES_F32: return "vertices";
    case guff::v1::POSE_VERTICES_Q16: return "vertices16";
    default: return "none";
  }
}

}  // namespace

int spawn_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({"type", "x", "y", "z", "heading", "state"}), {"json"});
  if (!args.ok()) return std::fprintf(stderr, "guff spawn: %s\n", args.error().c_str()), 1;
  double x = 0, y = 0, z = 0, heading = 0;
  if (!number(args, "x", x) || !number(args, "y", y) || !number(args, "z", z) || !number(args, "heading", heading))
    return 1;
  Connection c = connect(args);
  guff::v1::SpawnRequest req;
  req.set_type(args.get("type").value_or("soldier"));
  req.mutable_position()->set_x(static_cast<float>(x));
  req.mutable_position()->set_y(static_cast<float>(y));
  req.mutable_position()->set_z(static_cast<float>(z));
  req.set_heading(static_cast<float>(heading));
  req.set_state(args.get("state").value_or(""));
  guff::v1::SpawnReply reply;
  const grpc::Status s = c.stub->Spawn(c.context(c.timeout).get(), req, &reply);
  if (!s.ok()) return fail_status("spawn", s);
  if (args.has("json")) std::printf("{\"id\": %u}\n", reply.id());
  else std::printf("%u\n", reply.id());
  return 0;
}

int despawn_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({}), {"json"});
  uint32_t id = 0;
  if (!args.ok() || args.positional().size() != 1 || !parse_u32(args.positional()[0], id))
    return std::fprintf(stderr, "usage: guff despawn ID [--server HOST:PORT] [--token T]\n"), 1;
  Connection c = connect(args);
  guff::v1::DespawnRequest req;
  req.set_id(id);
  guff::v1::DespawnReply reply;
  const grpc::Status s = c.stub->Despawn(c.context(c.timeout).get(), req, &reply);
  if (!s.ok()) return fail_status("despawn", s);
  if (args.has("json")) std::printf("{\"despawned\": %u}\n", id);
  return 0;
}

int event_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({"state", "damage"}), {"json"});
  uint32_t id = 0;
  const auto& pos = args.positional();
  const bool shape_ok = args.ok() && !pos.empty() && parse_u32(pos[0], id) &&
                        ((pos.size() == 2) + args.has("state") + args.has("damage")) == 1;
  if (!shape_ok)
    return std::fprintf(stderr, "usage: guff event ID EVENT | guff event ID --state STATE | guff event ID --damage HITS\n"), 1;
  Connection c = connect(args);
  guff::v1::CommandRequest req;
  if (pos.size() == 2) {
    req.mutable_event()->set_id(id);
    req.mutable_event()->set_event(pos[1]);
  } else if (auto st = args.get("state")) {
    req.mutable_force_state()->set_id(id);
    req.mutable_force_state()->set_state(*st);
  } else {
    uint32_t hits = 0;
    if (!parse_u32(*args.get("damage"), hits)) return std::fprintf(stderr, "guff event: --damage needs a count\n"), 1;
    req.mutable_damage()->set_id(id);
    req.mutable_damage()->set_hits(hits);
  }
  guff::v1::CommandReply reply;
  const grpc::Status s = c.stub->Command(c.context(c.timeout).get(), req, &reply);
  if (!s.ok()) return fail_status("event", s);
  if (args.has("json")) std::printf("{\"ok\": true}\n");
  return 0;
}

int snapshot_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({}), {"json"});
  if (!args.ok()) return std::fprintf(stderr, "guff snapshot: %s\n", args.error().c_str()), 1;
  Connection c = connect(args);
  guff::v1::Snapshot snap;
  const grpc::Status s = c.stub->GetSnapshot(c.context(c.timeout).get(), {}, &snap);
  if (!s.ok()) return fail_status("snapshot", s);
  if (args.has("json")) {
    std::string out = "{\"tick\": " + std::to_string(snap.tick()) + ", \"time\": " + std::to_string(snap.time()) +
                      ", \"characters\": [";
    for (int i = 0; i < snap.characters_size(); ++i) {
      const auto& ch = snap.characters(i);
      char buf[256];
      out += i ? ", " : "";
      out += "{\"id\": " + std::to_string(ch.id()) + ", \"type\": ";
      append_json_string(out, ch.type());
      out += ", \"state\": ";
      append_json_string(out, ch.state());
      out += ", \"sequence\": ";
      append_json_string(out, ch.sequence());
      std::snprintf(buf, sizeof buf, ", \"frame\": %.3f, \"life\": %d, \"position\": [%.3f, %.3f, %.3f]}", ch.frame(),
                    ch.life(), static_cast<double>(ch.position().x()), static_cast<double>(ch.position().y()),
                    static_cast<double>(ch.position().z()));
      out += buf;
    }
    out += "], \"entities\": " + std::to_string(snap.entities_size()) + "}\n";
    std::fputs(out.c_str(), stdout);
  } else {
    std::printf("tick %llu, time %.2f s, %d characters, %d entities\n", static_cast<unsigned long long>(snap.tick()),
                snap.time(), snap.characters_size(), snap.entities_size());
    for (const auto& ch : snap.characters())
      std::printf("  %5u %-10s %-8s %-12s frame %7.2f life %d\n", ch.id(), ch.type().c_str(), ch.state().c_str(),
                  ch.sequence().c_str(), ch.frame(), ch.life());
  }
  return 0;
}

int watch_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({"fps", "format", "ids", "seconds"}), {"json"});
  if (!args.ok()) return std::fprintf(stderr, "guff watch: %s\n", args.error().c_str()), 1;
  double fps = 30, seconds = 0;
  if (!number(args, "fps", fps) || !number(args, "seconds", seconds)) return 1;
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;
  if (auto f = args.get("format"); f && !parse_format(*f, format))
    return std::fprintf(stderr, "guff watch: --format is none|local|model|quantized|vertices|vertices16\n"), 1;
  Connection c = connect(args);
  guff::v1::ListTypesReply types;
  if (grpc::Status s = c.stub->ListTypes(c.context(c.timeout).get(), {}, &types); !s.ok()) return fail_status("watch", s);
  guff::v1::ClientReport report;
  report.set_fps(fps);
  report.set_format(format);
  if (auto ids = args.get("ids"); ids && !parse_id_list(*ids, report))
    return std::fprintf(stderr, "guff watch: bad --ids\n"), 1;
  grpc::ClientContext ctx;
  if (!c.token.empty()) ctx.AddMetadata("authorization", "Bearer " + c.token);
  if (seconds > 0)
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(seconds + 10)));
  auto stream = c.stub->Stream(&ctx);
  stream->Write(report);
  const bool json = args.has("json");
  const auto start = Clock::now();
  auto window = start;
  int window_frames = 0;
  size_t window_bytes = 0;
  double shown_fps = 0, shown_bps = 0, latency_ms = 0;
  guff::v1::Frame f;
  std::string line;
  while (stream->Read(&f)) {
    const double lat = static_cast<double>(unix_ns_now() - f.sampled_unix_ns()) * 1e-6;
    ++window_frames;
    window_bytes += f.ByteSizeLong();
    const auto now = Clock::now();
    const double age = std::chrono::duration<double>(now - window).count();
    if (age >= 1.0) {
      shown_fps = window_frames / age;
      shown_bps = static_cast<double>(window_bytes) / age;
      window = now;
      window_frames = 0;
      window_bytes = 0;
    }
    latency_ms = lat;
    if (json) {
      line = frame_json_line(f, types, lat);
      std::fputs(line.c_str(), stdout);
      std::fflush(stdout);
    } else {
      // A live view: redraw in place (ANSI home + clear).
      std::printf("\x1b[H\x1b[2Jguff watch %s  tick %llu  %.1f fps  %.1f KiB/s  latency %.2f ms  drops %llu\n\n",
                  c.server.c_str(), static_cast<unsigned long long>(f.tick()), shown_fps, shown_bps / 1024.0,
                  latency_ms, static_cast<unsigned long long>(f.drops()));
      std::printf("  %5s %-8s %-12s %8s %22s\n", "id", "state", "sequence", "frame", "position");
      for (const auto& ch : f.characters()) {
        const auto& type = types.types(static_cast<int>(ch.type_index()));
        std::printf("  %5u %-8s %-12s %8.2f  (%6.0f, %6.0f, %4.0f)\n", ch.id(),
                    type.states(static_cast<int>(ch.state_index())).c_str(),
                    type.sequences(static_cast<int>(ch.sequence_index())).c_str(), ch.frame(),
                    static_cast<double>(ch.position().x()), static_cast<double>(ch.position().y()),
                    static_cast<double>(ch.position().z()));
      }
      std::fflush(stdout);
    }
    if (seconds > 0 && std::chrono::duration<double>(Clock::now() - start).count() >= seconds) {
      ctx.TryCancel();
      break;
    }
  }
  const grpc::Status s = stream->Finish();
  if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED) return fail_status("watch", s);
  return 0;
}

int load_main(int argc, char** argv, int first) {
  Args args(argc, argv, first, with_common({"clients", "characters", "fps", "seconds", "format", "watch"}),
            {"json", "any-host"});
  if (!args.ok()) return std::fprintf(stderr, "guff load: %s\n", args.error().c_str()), 1;
  double clients = 4, characters = 0, fps = 30, seconds = 5, watch = 0;
  if (!number(args, "clients", clients) || !number(args, "characters", characters) || !number(args, "fps", fps) ||
      !number(args, "seconds", seconds) || !number(args, "watch", watch))
    return 1;
  if (watch < 0 || watch > 10000 || watch != std::floor(watch))
    return std::fprintf(stderr, "guff load: --watch is a count of characters per client, 0..10000 (0: all)\n"), 1;
  // Bounded in time and count, loopback unless asked otherwise.
  if (clients < 1 || clients > 1000 || characters < 0 || characters > 20000 || seconds <= 0 || seconds > 600 ||
      !(fps > 0 && fps <= 1000))
    return std::fprintf(stderr, "guff load: --clients 1..1000, --characters 0..20000, --seconds (0, 600], --fps (0, 1000]\n"), 1;
  guff::v1::PoseFormat format = guff::v1::POSE_JOINTS_QUANTIZED;
  if (auto f = args.get("format"); f && !parse_format(*f, format))
    return std::fprintf(stderr, "guff load: --format is none|local|model|quantized|vertices|vertices16\n"), 1;
  Connection c = connect(args);
  const std::string host = c.server.substr(0, c.server.rfind(':'));
  if (!args.has("any-host") && host != "127.0.0.1" && host != "localhost" && host != "[::1]")
    return std::fprintf(stderr, "guff load: refusing a non-loopback server without --any-host\n"), 1;
  const bool json = args.has("json");
  std::vector<uint32_t> spawned;
  for (int i = 0; i < static_cast<int>(characters); ++i) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.mutable_position()->set_x(static_cast<float>((i % 100) * 150));
    req.mutable_position()->set_y(static_cast<float>((i / 100) * 150));
    req.set_state(i % 2 ? "idle" : "patrol");
    guff::v1::SpawnReply reply;
    const grpc::Status s = c.stub->Spawn(c.context(c.timeout).get(), req, &reply);
    if (!s.ok()) return fail_status("load (spawn)", s);
    spawned.push_back(reply.id());
  }
  // --watch K: client i watches K characters, i*K onwards (wrapping) in the list of ids — the
  // ones spawned here, or, with --characters 0, every character the server has.
  std::vector<uint32_t> pool = spawned;
  if (watch > 0 && pool.empty()) {
    guff::v1::Snapshot snap;
    const grpc::Status s = c.stub->GetSnapshot(c.context(std::max(30.0, c.timeout)).get(), {}, &snap);
    if (!s.ok()) return fail_status("load (snapshot)", s);
    for (const auto& ch : snap.characters()) pool.push_back(ch.id());
    if (pool.empty()) return std::fprintf(stderr, "guff load: --watch needs characters (the server has none)\n"), 1;
  }
  const auto interest_of = [&](int client, guff::v1::ClientReport& r) {
    if (watch <= 0) return;
    auto* ids = r.mutable_interest()->mutable_ids();
    const size_t k = static_cast<size_t>(watch);
    for (size_t j = 0; j < std::min(k, pool.size()); ++j)
      ids->add_ids(pool[(static_cast<size_t>(client) * k + j) % pool.size()]);
  };
  std::mutex mu;
  std::vector<double> latencies;
  std::vector<double> client_fps;
  std::atomic<uint64_t> frames{0}, bytes{0}, errors{0}, character_frames{0}, drops{0};
  std::atomic<bool> measuring{false};
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  for (int i = 0; i < static_cast<int>(clients); ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    if (!c.token.empty()) contexts.back()->AddMetadata("authorization", "Bearer " + c.token);
    contexts.back()->set_deadline(std::chrono::system_clock::now() +
                                  std::chrono::seconds(static_cast<long>(seconds) + 30));
  }
  std::vector<std::thread> threads;
  double window = 0.0;  // the measured window's length, set before the streams are cancelled
  for (int i = 0; i < static_cast<int>(clients); ++i) {
    threads.emplace_back([&, i] {
      auto channel = c.new_channel();
      auto stub = guff::v1::Guff::NewStub(channel);
      grpc::ClientContext& ctx = *contexts[static_cast<size_t>(i)];
      auto stream = stub->Stream(&ctx);
      guff::v1::ClientReport r;
      r.set_fps(fps);
      r.set_format(format);
      interest_of(i, r);
      stream->Write(r);
      std::vector<double> mine;
      guff::v1::Frame f;
      uint64_t drops_before = 0, drops_now = 0;
      bool counted = false;
      while (stream->Read(&f)) {
        if (!measuring.load()) {  // warm-up (the first second), or the window has closed
          if (counted) break;
          drops_before = f.drops();
          continue;
        }
        counted = true;
        drops_now = f.drops();
        bytes.fetch_add(f.ByteSizeLong());
        character_frames.fetch_add(static_cast<uint64_t>(f.characters_size()));
        mine.push_back(static_cast<double>(unix_ns_now() - f.sampled_unix_ns()) * 1e-6);
      }
      ctx.TryCancel();
      const grpc::Status s = stream->Finish();
      if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED && errors.fetch_add(1) < 5)
        std::fprintf(stderr, "guff load: client %d: %s (%d)\n", i, s.error_message().c_str(),
                     static_cast<int>(s.error_code()));
      if (counted) drops.fetch_add(drops_now - std::min(drops_now, drops_before));
      frames.fetch_add(mine.size());
      std::lock_guard lock(mu);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
      client_fps.push_back(static_cast<double>(mine.size()));
    });
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  measuring = true;
  const auto t0 = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - t0).count() < seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(500L, static_cast<long>(seconds * 1000.0))));
    if (!json)
      std::fprintf(stderr, "\rguff load: %.1f s of %.0f, %llu bytes", std::chrono::duration<double>(Clock::now() - t0).count(),
                   seconds, static_cast<unsigned long long>(bytes.load()));
  }
  measuring = false;
  window = std::chrono::duration<double>(Clock::now() - t0).count();
  guff::v1::ServerInfo info;  // the server's own view of the load, while it is still on
  const bool have_info = c.stub->GetServerInfo(c.context(c.timeout).get(), {}, &info).ok();
  const auto& st = info.stats();
  for (auto& ctx : contexts) ctx->TryCancel();
  for (auto& t : threads) t.join();
  if (!json) std::fputc('\n', stderr);
  for (uint32_t id : spawned) {
    guff::v1::DespawnRequest req;
    req.set_id(id);
    guff::v1::DespawnReply reply;
    (void)c.stub->Despawn(c.context(c.timeout).get(), req, &reply);
  }
  const double elapsed = window;
  for (double& f : client_fps) f /= elapsed;
  const double fps_total = static_cast<double>(frames.load()) / elapsed;
  const double mx = latencies.empty() ? 0.0 : *std::max_element(latencies.begin(), latencies.end());
  const double p50 = percentile(latencies, 0.5), p90 = percentile(latencies, 0.9), p99 = percentile(latencies, 0.99);
  const double fps_min = client_fps.empty() ? 0.0 : *std::min_element(client_fps.begin(), client_fps.end());
  const double fps_median = percentile(client_fps, 0.5);
  const double per_character =
      character_frames.load() ? static_cast<double>(bytes.load()) / static_cast<double>(character_frames.load()) : 0.0;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "{\"clients\": %d, \"characters\": %d, \"watch\": %d, \"fps\": %g, \"format\": \"%s\", "
                "\"seconds\": %.2f, \"frames\": %llu, \"frames_per_second\": %.2f, "
                "\"client_fps\": {\"min\": %.2f, \"median\": %.2f}, \"drops\": %llu, \"errors\": %llu, "
                "\"bytes_per_second\": %.0f, \"bytes_per_character_frame\": %.1f, "
                "\"latency_ms\": {\"p50\": %.3f, \"p90\": %.3f, \"p99\": %.3f, \"max\": %.3f}, "
                "\"server\": {\"characters\": %u, \"streams\": %u, \"tick_budget_ms\": %.2f, \"world_ms\": %.2f, "
                "\"fan_out_ms\": %.2f, \"late_ticks\": %llu}}\n",
                static_cast<int>(clients), static_cast<int>(characters), static_cast<int>(watch), fps,
                format_label(format), elapsed, static_cast<unsigned long long>(frames.load()), fps_total, fps_min,
                fps_median, static_cast<unsigned long long>(drops.load()),
                static_cast<unsigned long long>(errors.load()), static_cast<double>(bytes.load()) / elapsed,
                per_character, p50, p90, p99, mx, have_info ? st.characters() : 0u, have_info ? st.streams() : 0u,
                st.tick_budget_ms(), st.world_ms(), st.fan_out_ms(), static_cast<unsigned long long>(st.late_ticks()));
  std::fputs(buf, stdout);
  return errors.load() == 0 ? 0 : 1;
}

}  // namespace guff::cli
