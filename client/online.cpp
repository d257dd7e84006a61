// guff spawn|despawn|event|snapshot|watch: the online subcommands, thin gRPC clients of guffd on
// guff::client (Connection; watch streams through Subscription). guff load: client/load.cpp.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "guff/base/json.h"
#include "guff/client/snapshot.h"
#include "guff/client/subscription.h"
#include "guff/v1/guff.grpc.pb.h"
#include "online_common.h"
#include "progress.h"

namespace guff::cli {
namespace {

using Clock = std::chrono::steady_clock;

const NumberSpec kCoordinate{.lo = -1e9, .hi = 1e9};
const NumberSpec kId{.lo = 0, .hi = 4294967295.0, .integer = true, .needs = "a character id"};

// ---- spawn, despawn, event, snapshot --------------------------------------------------------------

struct SpawnFlags {
  ServerFlags server;
  std::string type = "soldier", state;
  double x = 0, y = 0, z = 0, heading = 0;
  bool json = false;
};

int spawn(const SpawnFlags& o) {
  auto c = connect(o.server);
  if (!c) return 1;
  guff::v1::SpawnRequest req;
  req.set_type(o.type);
  req.mutable_position()->set_x(static_cast<float>(o.x));
  req.mutable_position()->set_y(static_cast<float>(o.y));
  req.mutable_position()->set_z(static_cast<float>(o.z));
  req.set_heading(static_cast<float>(o.heading));
  req.set_state(o.state);
  guff::v1::SpawnReply reply;
  const grpc::Status s = c->stub().Spawn(c->context().get(), req, &reply);
  if (!s.ok()) return fail_status("spawn", s);
  if (o.json) std::printf("{\"id\": %u}\n", reply.id());
  else std::printf("%u\n", reply.id());
  return 0;
}

struct DespawnFlags {
  ServerFlags server;
  double id = 0;
  bool json = false;
};

int despawn(const DespawnFlags& o) {
  auto c = connect(o.server);
  if (!c) return 1;
  guff::v1::DespawnRequest req;
  req.set_id(static_cast<uint32_t>(o.id));
  guff::v1::DespawnReply reply;
  const grpc::Status s = c->stub().Despawn(c->context().get(), req, &reply);
  if (!s.ok()) return fail_status("despawn", s);
  if (o.json) std::printf("{\"despawned\": %u}\n", req.id());
  return 0;
}

struct EventFlags {
  ServerFlags server;
  double id = 0;
  std::string event, state;
  long long damage = -1;
  bool json = false;
};

int event(const EventFlags& o) {
  if ((!o.event.empty()) + (!o.state.empty()) + (o.damage >= 0) != 1)
    return fail("guff event", "give one of EVENT, --state STATE or --damage HITS");
  auto c = connect(o.server);
  if (!c) return 1;
  const auto id = static_cast<uint32_t>(o.id);
  guff::v1::CommandRequest req;
  if (!o.event.empty()) {
    req.mutable_event()->set_id(id);
    req.mutable_event()->set_event(o.event);
  } else if (!o.state.empty()) {
    req.mutable_force_state()->set_id(id);
    req.mutable_force_state()->set_state(o.state);
  } else {
    req.mutable_damage()->set_id(id);
    req.mutable_damage()->set_hits(static_cast<uint32_t>(o.damage));
  }
  guff::v1::CommandReply reply;
  const grpc::Status s = c->stub().Command(c->context().get(), req, &reply);
  if (!s.ok()) return fail_status("event", s);
  if (o.json) std::printf("{\"ok\": true}\n");
  return 0;
}

struct SnapshotFlags {
  ServerFlags server;
  bool json = false;
  std::string output;         // -o: download the binary snapshot there
  long long chunk_bytes = 0;  // 0: the server's default
};

// guff snapshot -o FILE: the world's binary snapshot through DownloadSnapshot, written crash-safe.
int download(const client::Connection& c, const SnapshotFlags& o) {
  client::DownloadOptions d;
  d.chunk_bytes = static_cast<uint32_t>(o.chunk_bytes);
  d.timeout = std::max(600.0, o.server.timeout);
  Progress progress("snapshot", "KiB", progress_wanted(stderr_is_tty(), o.json));
  d.progress = [&progress](uint64_t received, uint64_t total) {
    progress.update(static_cast<double>(received) / 1024.0,
                    total == 0 ? -1.0 : static_cast<double>(received) / static_cast<double>(total));
  };
  auto got = client::download_snapshot_to(c, o.output, d);
  progress.finish();
  if (!got.ok()) {
    std::fprintf(stderr, "guff snapshot: %s\n", got.error().to_string().c_str());
    return 1;
  }
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", got->crc32c);
  if (o.json) {
    std::string out = "{\"path\": ";
    append_json_string(out, o.output);
    out += ", \"bytes\": " + std::to_string(got->bytes.size()) + ", \"chunks\": " + std::to_string(got->chunks) +
           ", \"crc32c\": \"" + crc + "\", \"tick\": " + std::to_string(got->tick) + "}\n";
    std::fputs(out.c_str(), stdout);
  } else {
    std::printf("snapshot of tick %llu: %zu bytes in %d chunk%s, CRC-32C %s, written to %s\n",
                static_cast<unsigned long long>(got->tick), got->bytes.size(), got->chunks, got->chunks == 1 ? "" : "s",
                crc, o.output.c_str());
  }
  return 0;
}

int snapshot(const SnapshotFlags& o) {
  auto c = connect(o.server);
  if (!c) return 1;
  if (!o.output.empty()) return download(*c, o);
  guff::v1::Snapshot snap;
  const grpc::Status s = c->stub().GetSnapshot(c->context().get(), {}, &snap);
  if (!s.ok()) return fail_status("snapshot", s);
  if (o.json) {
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

struct WatchFlags {
  ServerFlags server;
  double fps = 30, seconds = 0;
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;
  std::vector<uint32_t> ids;
  long long max_kbps = 0;
  bool json = false, reconnect = false;
  std::string note;  // a line under the live view's header (tools/demo.sh: the viewer's URL)
};

// The frames are printed on the subscription's thread as they arrive (a slow terminal slows the
// reading, and the server's drops show it, as for any reader). --reconnect: a stream that ends
// for a retryable reason is reopened with backoff (guff/client/subscription.h); the types are
// fetched again for each new session (a restarted server may have others).
int watch(const WatchFlags& o) {
  auto c = connect(o.server);
  if (!c) return 1;
  guff::v1::ListTypesReply types;
  if (grpc::Status s = c->stub().ListTypes(c->context().get(), {}, &types); !s.ok()) return fail_status("watch", s);
  client::SubscribeOptions so = stream_options(o.fps, o.format, o.ids);
  so.reconnect = o.reconnect;
  so.max_kbps = static_cast<uint32_t>(o.max_kbps);
  so.on_status = [](const grpc::Status& s, client::SubscriptionState next) {
    if (next == client::SubscriptionState::kBackingOff)
      std::fprintf(stderr, "guff watch: the stream ended (%d: %s); reconnecting\n", static_cast<int>(s.error_code()),
                   s.error_message().c_str());
  };
  const double seconds = o.seconds;
  const bool json = o.json;
  const auto start = Clock::now();
  std::atomic<bool> done{false};
  std::atomic<client::Subscription*> self{nullptr};
  uint64_t types_session = 1;
  std::string line;
  // The rows shown: a budgeted stream's deferred characters keep their last row (marked *).
  std::map<uint32_t, std::string> rows;
  std::vector<uint32_t> deferred;
  auto sub = client::Subscription::start(*c, so, [&](const guff::v1::Frame& f, const client::FrameMeta& m) {
    if (done.load()) return;
    if (m.session != types_session) {  // a new stream after a reconnect
      types_session = m.session;
      guff::v1::ListTypesReply fresh;
      if (c->stub().ListTypes(c->context().get(), {}, &fresh).ok()) types = std::move(fresh);
    }
    const double lat = static_cast<double>(m.received_unix_ns - f.sampled_unix_ns()) * 1e-6;
    if (json) {
      line = frame_json_line(f, types, lat);
      std::fputs(line.c_str(), stdout);
      std::fflush(stdout);
    } else {
      client::Stats st;
      if (client::Subscription* s = self.load()) st = s->stats();
      // A live view: redraw in place (ANSI home + clear).
      std::printf("\x1b[H\x1b[2Jguff watch %s  %s  tick %llu  %.1f fps  %.1f KiB/s  latency %.2f ms  drops %llu",
                  o.server.server.c_str(), format_name(o.format), static_cast<unsigned long long>(f.tick()), st.fps,
                  st.bytes_per_second / 1024.0, lat,
                  static_cast<unsigned long long>(std::max<uint64_t>(st.server_drops, f.drops())));
      if (st.reconnects > 0) std::printf("  reconnects %llu", static_cast<unsigned long long>(st.reconnects));
      deferred.clear();
      uint32_t id = 0;
      for (uint32_t gap : f.deferred_id_gaps()) deferred.push_back(id += gap);
      if (f.max_kbps() > 0)
        std::printf("\nbudget %u kbit/s: %.1f used, %d sent, %zu deferred (*)", f.max_kbps(),
                    static_cast<double>(f.budget_kbps()), f.characters_size(), deferred.size());
      if (!o.note.empty()) std::printf("\n%s", o.note.c_str());
      std::printf("\n\n  %5s %-8s %-12s %8s %22s\n", "id", "state", "sequence", "frame", "position");
      for (auto it = rows.begin(); it != rows.end();)  // gone: neither sent nor deferred
        it = std::binary_search(deferred.begin(), deferred.end(), it->first) ? std::next(it) : rows.erase(it);
      for (const auto& ch : f.characters()) {
        static const guff::v1::CharacterTypeInfo kUnknown;  // an index a fresh ListTypes did not cover
        const bool known = ch.type_index() < static_cast<uint32_t>(types.types_size());
        const auto& type = known ? types.types(static_cast<int>(ch.type_index())) : kUnknown;
        const auto name = [](const auto& names, uint32_t i) {
          return i < static_cast<uint32_t>(names.size()) ? names[static_cast<int>(i)].c_str() : "?";
        };
        char row[160];
        std::snprintf(row, sizeof row, "%5u %-8s %-12s %8.2f  (%6.0f, %6.0f, %4.0f)", ch.id(),
                      name(type.states(), ch.state_index()), name(type.sequences(), ch.sequence_index()), ch.frame(),
                      static_cast<double>(ch.position().x()), static_cast<double>(ch.position().y()),
                      static_cast<double>(ch.position().z()));
        rows[ch.id()] = row;
      }
      for (const auto& [row_id, row] : rows)
        std::printf(" %c%s\n", std::binary_search(deferred.begin(), deferred.end(), row_id) ? '*' : ' ', row.c_str());
      std::fflush(stdout);
    }
    if (seconds > 0 && std::chrono::duration<double>(Clock::now() - start).count() >= seconds) {
      done = true;
      if (client::Subscription* s = self.load()) s->stop();  // from the callback: ends after it returns
    }
  });
  if (!sub.ok()) return std::fprintf(stderr, "guff watch: %s\n", sub.error().message.c_str()), 1;
  self = sub->get();
  // --seconds S ends the watch at the first frame after S; without a frame by S + 10 s it fails as
  // the stream's deadline did.
  const auto guard = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds + 10));
  while (!(*sub)->wait_stopped(std::chrono::milliseconds(100)) && !done.load()) {
    if (seconds > 0 && Clock::now() >= guard) {
      (*sub)->stop();
      return fail_status("watch", grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "Deadline Exceeded"));
    }
  }
  (*sub)->stop();
  const grpc::Status s = (*sub)->last_status();
  if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED) return fail_status("watch", s);
  return 0;
}

}  // namespace

void add_online(CLI::App& app, Command& chosen) {
  {
    auto o = std::make_shared<SpawnFlags>();
    CLI::App* cmd = add_command(app, "spawn", "spawns a character; prints its id", kOnline);
    add_text(*cmd, "--type", o->type, "character type (default soldier; guffd --types adds more)", "TYPE");
    add_number(*cmd, "x", o->x, kCoordinate, "position", "X");
    add_number(*cmd, "y", o->y, kCoordinate, "position", "Y");
    add_number(*cmd, "z", o->z, kCoordinate, "position", "Z");
    add_number(*cmd, "heading", o->heading, {.lo = -1e6, .hi = 1e6}, "heading in radians", "RAD");
    add_text(*cmd, "--state", o->state, "initial state (default: the type's first)", "S");
    add_json(*cmd, o->json, "print {\"id\": ID}");
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return spawn(*o); }; });
  }
  {
    auto o = std::make_shared<DespawnFlags>();
    CLI::App* cmd = add_command(app, "despawn", "removes a character", kOnline);
    add_number(*cmd, "ID", o->id, kId, "the character", "ID")->required();
    add_json(*cmd, o->json, "print {\"despawned\": ID}");
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return despawn(*o); }; });
  }
  {
    auto o = std::make_shared<EventFlags>();
    CLI::App* cmd =
        add_command(app, "event", "sends an event (ID EVENT), forces a state (--state) or damage (--damage)", kOnline);
    add_number(*cmd, "ID", o->id, kId, "the character", "ID")->required();
    add_text(*cmd, "EVENT", o->event, "the event (as the type's transitions name it)", "EVENT");
    add_text(*cmd, "--state", o->state, "force this state", "STATE");
    add_integer(*cmd, "damage", o->damage, {.lo = 0, .hi = 1e6, .needs = "a count of hits"}, "hits", "HITS");
    add_json(*cmd, o->json, "print {\"ok\": true}");
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return event(*o); }; });
  }
  {
    auto o = std::make_shared<SnapshotFlags>();
    CLI::App* cmd =
        add_command(app, "snapshot",
                    "every character's state, sequence, frame, life, position; -o: the world's binary snapshot",
                    kOnline);
    add_output(*cmd, o->output,
               "download the world's binary snapshot (any size, in chunks) to FILE, written crash-safe; guffd "
               "--snapshot-in loads it",
               "FILE", false);
    add_integer(*cmd, "chunk-bytes", o->chunk_bytes,
                {.lo = 0, .hi = 2 << 20, .needs = "0 (the server's 1 MiB) or 4096..2097152"},
                "bytes per chunk of the download (default 0: the server's 1 MiB)");
    add_json(*cmd, o->json);
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return snapshot(*o); }; });
  }
  {
    auto o = std::make_shared<WatchFlags>();
    CLI::App* cmd = add_command(app, "watch", "live view of one stream (--json: one JSON line per frame)", kOnline);
    add_fps(*cmd, o->fps, "frames per second asked for (default 30)");
    add_format(*cmd, o->format,
               "pose format: none|local|model|quantized|delta|state|vertices|vertices16 (default none)");
    add_ids(*cmd, o->ids, "watch only these characters");
    add_integer(*cmd, "max-kbps", o->max_kbps, {.lo = 0, .hi = 1e6, .needs = "0 (none) or 16..1000000 kbit/s"},
                "a bandwidth budget (default 0: none); the header shows it and what the stream used,\n"
                "and deferred characters keep their last row, marked *",
                "KBPS");
    add_seconds(*cmd, o->seconds, "stop after S seconds (default: until Ctrl-C)");
    add_json(*cmd, o->json, "one JSON line per frame");
    cmd->add_flag("--reconnect", o->reconnect,
                  "when the stream ends for a retryable reason (server gone or restarting), reopen it\n"
                  "with backoff and the same settings (default: exit with the stream's status)");
    cmd->add_option("--note", o->note, "a line to show under the live view's header (not with --json)")
        ->type_name("TEXT");
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return watch(*o); }; });
  }
  add_load(app, chosen);  // client/load.cpp; last, as before
}

}  // namespace guff::cli
