// guff load: the load generator. C clients, each a stream (and a channel) of its own at F fps in
// one pose format, measured over a window after a second of warm-up: frames/s, drops, errors,
// bytes/s and sample -> receipt latency, and the server's own figures (GetServerInfo). With
// --event-latency, command -> frame latency too (load_probe.h); with --count-only the clients count
// frames without decoding them (load_count.h). One JSON line on stdout.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "commands.h"
#include "guff/client/assets.h"
#include "guff/client/pose.h"
#include "guff/client/sample_locally.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"
#include "guff/v1/guff.grpc.pb.h"
#include "load_count.h"
#include "load_probe.h"
#include "load_reference.h"
#include "online_common.h"
#include "progress.h"

namespace guff::cli {
namespace {

using Clock = std::chrono::steady_clock;

// "\"event_latency_ms\": {...}, ": every command's latency and each kind's; `text` also prints
// a line for people on stderr.
std::string event_latency_json(EventProbe::Result& r, bool text) {
  std::vector<double> all;
  uint64_t missed = 0;
  std::string kinds;
  const std::pair<const char*, EventProbe::Kind*> each[] = {{"spawn", &r.spawn},
                                                            {"event", &r.event},
                                                            {"damage", &r.damage},
                                                            {"state", &r.state}};
  for (const auto& [name, k] : each) {
    all.insert(all.end(), k->ms.begin(), k->ms.end());
    missed += k->missed;
    char buf[160];
    std::snprintf(buf, sizeof buf, ", \"%s\": {\"samples\": %zu, \"missed\": %llu, \"p50\": %.3f, \"p99\": %.3f}", name,
                  k->ms.size(), static_cast<unsigned long long>(k->missed), percentile(k->ms, 0.5),
                  percentile(k->ms, 0.99));
    kinds += buf;
  }
  const double mx = all.empty() ? 0.0 : *std::max_element(all.begin(), all.end());
  const double p50 = percentile(all, 0.5), p99 = percentile(all, 0.99);
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "\"event_latency_ms\": {\"samples\": %zu, \"missed\": %llu, \"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f",
      all.size(), static_cast<unsigned long long>(missed), p50, p99, mx);
  if (text)
    std::fprintf(
        stderr,
        "guff load: command -> frame latency p50 %.2f ms, p99 %.2f ms, max %.2f ms (%zu commands, %llu missed)\n", p50,
        p99, mx, all.size(), static_cast<unsigned long long>(missed));
  return buf + kinds + "}, ";
}

struct LoadFlags {
  ServerFlags server;
  long long clients = 4, characters = 0, watch = 0;
  double fps = 30, seconds = 5;
  guff::v1::PoseFormat format = guff::v1::POSE_JOINTS_QUANTIZED;
  long long max_kbps = 0;
  std::optional<client::View> eye;  // --eye X,Y,Z: the budget's eye (no cone)
  std::string reference;            // --reference HOST:PORT: the pose error against the authoritative poses
  bool json = false, any_host = false, event_latency = false, count_only = false;
};

// "X,Y,Z": three finite coordinates within 1e7 (the server's limit).
bool parse_point(const std::string& s, std::array<float, 3>& out) {
  size_t at = 0;
  for (int i = 0; i < 3; ++i) {
    const size_t end = i < 2 ? s.find(',', at) : s.size();
    if (end == std::string::npos || end == at) return false;
    const std::string part = s.substr(at, end - at);
    char* rest = nullptr;
    const float v = std::strtof(part.c_str(), &rest);
    if (rest == part.c_str() || *rest != '\0' || !std::isfinite(v) || std::fabs(v) > 1e7f) return false;
    out[static_cast<size_t>(i)] = v;
    at = end + 1;
  }
  return true;
}

guff::v1::ClientReport counting_report(double fps, guff::v1::PoseFormat format, const std::vector<uint32_t>& ids,
                                       uint32_t max_kbps) {
  guff::v1::ClientReport r;
  r.set_fps(fps);
  r.set_format(format);
  r.set_max_kbps(max_kbps);
  if (!ids.empty())
    for (uint32_t id : ids) r.mutable_interest()->mutable_ids()->add_ids(id);
  return r;
}

// One load client's figures, written on its subscription's thread, read after it stopped.
struct LoadClient {
  std::vector<double> latencies;  // ms, the measured window's frames
  uint64_t drops_before = 0, drops_now = 0;
  bool counted = false;
  // Pose step (joint formats): how far the pose a client shows jumps at each record: the largest
  // distance in the world between a joint and the same joint in the character's previous record
  // (world units). Skipped frames and a budget's deferrals make it larger; latency does not show.
  std::vector<double> pose_steps;
  std::unordered_map<uint32_t, ShownPose> shown;  // each character's joints as last received
  ReferencePoses::Figures errors;                 // --reference: against the authoritative poses
  std::vector<Transform> local, model;            // scratch
  std::vector<Vec3> joints;
  std::unique_ptr<client::LocalSampler> sampler;  // POSE_STATE: the poses sampled locally
  uint64_t unsampled = 0;                         // POSE_STATE records it could not sample
};

// A record's pose step (none for a character's first record; counted when `measured`); the record
// becomes what is shown. (Outside the measured window too: a POSE_STATE delta's baseline is a
// record the sampler must have received, and the subscription acknowledges every frame.)
void note_pose_step(LoadClient& me, const client::TypeTable& types, const guff::v1::CharacterFrame& c, uint64_t tick,
                    bool measured) {
  if (c.format() == guff::v1::POSE_STATE && me.sampler) {
    const client::TypeInfo* type = types.at(c.type_index());
    if (type == nullptr || me.sampler->receive(c.type_index(), c.id(), tick, c.pose()) != net::StateDecode::kOk ||
        !world_joints_of_local(*type, c, me.sampler->local(), me.model, me.joints)) {
      me.unsampled += measured ? 1 : 0;
      return;
    }
  } else if (!world_joints(types, c, me.local, me.model, me.joints)) {
    return;
  }
  ShownPose& last = me.shown[c.id()];
  if (measured && last.joints.size() == me.joints.size())
    me.pose_steps.push_back(largest_distance(me.joints, last.joints));
  last.joints.swap(me.joints);
  last.tick = tick;
}

struct Spread {
  double mean = 0.0, p99 = 0.0, max = 0.0;
};
Spread spread_of(std::vector<double> v) {
  Spread s;
  if (v.empty()) return s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  s.p99 = percentile(v, 0.99);
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

// {"mean", "p99", "max"} of `v` (world units or ticks), or null when empty.
std::string spread_json(const std::vector<double>& v) {
  if (v.empty()) return "null";
  const Spread s = spread_of(v);
  char buf[160];
  std::snprintf(buf, sizeof buf, "{\"mean\": %.3f, \"p99\": %.3f, \"max\": %.3f, \"samples\": %zu}", s.mean, s.p99,
                s.max, v.size());
  return buf;
}

int load(const LoadFlags& o) {
  auto conn = connect(o.server);
  if (!conn) return 1;
  const client::Connection& c = *conn;
  const double clients = static_cast<double>(o.clients), characters = static_cast<double>(o.characters);
  const double fps = o.fps, seconds = o.seconds, watch = static_cast<double>(o.watch);
  const guff::v1::PoseFormat format = o.format;
  const std::string host = o.server.server.substr(0, o.server.server.rfind(':'));
  if (!o.any_host && host != "127.0.0.1" && host != "localhost" && host != "[::1]")
    return std::fprintf(stderr, "guff load: refusing a non-loopback server without --any-host\n"), 1;
  const bool json = o.json;
  std::vector<uint32_t> spawned;
  for (int i = 0; i < static_cast<int>(characters); ++i) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.mutable_position()->set_x(static_cast<float>((i % 100) * 150));
    req.mutable_position()->set_y(static_cast<float>((i / 100) * 150));
    req.set_state(i % 2 ? "idle" : "patrol");
    guff::v1::SpawnReply reply;
    const grpc::Status s = c.stub().Spawn(c.context().get(), req, &reply);
    if (!s.ok()) return fail_status("load (spawn)", s);
    spawned.push_back(reply.id());
  }
  // --watch K: client i watches K characters, i*K onwards (wrapping) in the list of ids — the
  // ones spawned here, or, with --characters 0, every character the server has.
  std::vector<uint32_t> pool = spawned;
  if (watch > 0 && pool.empty()) {
    guff::v1::Snapshot snap;
    const grpc::Status s = c.stub().GetSnapshot(c.context(std::max(30.0, o.server.timeout)).get(), {}, &snap);
    if (!s.ok()) return fail_status("load (snapshot)", s);
    for (const auto& ch : snap.characters()) pool.push_back(ch.id());
    if (pool.empty()) return std::fprintf(stderr, "guff load: --watch needs characters (the server has none)\n"), 1;
  }
  const auto interest_of = [&](int client) {
    std::vector<uint32_t> ids;
    if (watch <= 0) return ids;
    const size_t k = static_cast<size_t>(watch);
    for (size_t j = 0; j < std::min(k, pool.size()); ++j)
      ids.push_back(pool[(static_cast<size_t>(client) * k + j) % pool.size()]);
    return ids;
  };
  std::atomic<uint64_t> frames_seen{0}, bytes{0}, character_frames{0}, pose_bytes{0}, pose_joints{0};
  std::atomic<uint64_t> deferred{0}, budget_bits{0};  // --max-kbps: deferred ids, Frame.budget_kbps summed (bits/s)
  const auto max_kbps = static_cast<uint32_t>(o.max_kbps);
  // Joints per type (ListTypes order), for bytes_per_joint.
  std::vector<uint32_t> type_joints;
  {
    guff::v1::ListTypesReply types;
    if (c.stub().ListTypes(c.context().get(), {}, &types).ok())
      for (const auto& t : types.types()) type_joints.push_back(static_cast<uint32_t>(t.joint_names_size()));
  }
  std::atomic<bool> measuring{false};
  const auto n = static_cast<size_t>(clients);
  // --format local/model/quantized/delta: the pose step (see LoadClient).
  std::optional<client::TypeTable> table;
  const bool sampled = format == guff::v1::POSE_STATE;  // poses sampled locally from the type's clips
  if ((client::is_joint_format(format) || sampled) && !o.count_only) {
    guff::v1::ListTypesReply list;
    if (c.stub().ListTypes(c.context().get(), {}, &list).ok())
      if (auto built = client::TypeTable::build(list); built.ok()) table = std::move(*built);
  }
  // --reference: the authoritative poses, over a second path to the same server.
  std::unique_ptr<ReferencePoses> reference;
  std::optional<client::Connection> reference_conn;
  if (!o.reference.empty()) {
    if (o.count_only)  // the clients do not decode: there is no shown pose to compare
      return std::fprintf(stderr, "guff load: --reference needs decoded frames; drop --count-only\n"), 1;
    if (!table)
      return std::fprintf(stderr,
                          "guff load: --reference needs a joint format (local, model, quantized, delta) or state\n"),
             1;
    ServerFlags rf = o.server;
    rf.server = o.reference;
    reference_conn = connect(rf);
    if (!reference_conn) return 1;
    guff::v1::ListTypesReply list;
    const grpc::Status s = reference_conn->stub().ListTypes(reference_conn->context().get(), {}, &list);
    if (!s.ok()) return fail_status("load (--reference)", s);
    std::vector<uint32_t> everyone;  // the union of the clients' interests (empty: all)
    if (watch > 0)
      for (size_t i = 0; i < n; ++i)
        for (uint32_t id : interest_of(static_cast<int>(i))) everyone.push_back(id);
    std::sort(everyone.begin(), everyone.end());
    everyone.erase(std::unique(everyone.begin(), everyone.end()), everyone.end());
    guff::v1::ServerInfo server_info;
    const grpc::Status si = reference_conn->stub().GetServerInfo(reference_conn->context().get(), {}, &server_info);
    if (!si.ok()) return fail_status("load (--reference)", si);
    auto started = ReferencePoses::start(*reference_conn, list, everyone, fps, server_info.tick_rate_hz());
    if (!started.ok()) return std::fprintf(stderr, "guff load: --reference: %s\n", started.error().message.c_str()), 1;
    reference = std::move(*started);
  }
  std::vector<LoadClient> state(n);
  if (table && sampled)  // each client samples on its own thread: a sampler each, every type's clips
    for (uint32_t t = 0; t < table->size(); ++t) {
      auto assets = client::fetch_type_assets(c, table->at(t)->name, true);
      if (!assets.ok()) return std::fprintf(stderr, "guff load: clips: %s\n", assets.error().message.c_str()), 1;
      for (LoadClient& me : state) {
        if (!me.sampler) me.sampler = std::make_unique<client::LocalSampler>();
        auto added = me.sampler->add_type(*table->at(t), assets->clips);
        if (!added.ok()) return std::fprintf(stderr, "guff load: clips: %s\n", added.error().message.c_str()), 1;
      }
    }
  std::vector<std::unique_ptr<client::Subscription>> subs;
  std::vector<std::unique_ptr<CountingStream>> counters;  // --count-only
  for (size_t i = 0; i < n; ++i) {
    if (o.count_only) {
      counters.push_back(
          std::make_unique<CountingStream>(c, counting_report(fps, format, interest_of(static_cast<int>(i)), max_kbps),
                                           measuring, frames_seen));
      counters.back()->start();
      continue;
    }
    // Each subscription opens a channel (a connection) of its own.
    client::SubscribeOptions so = stream_options(fps, format, interest_of(static_cast<int>(i)));
    so.max_kbps = max_kbps;
    so.view = o.eye;
    auto sub = client::Subscription::start(c, so, [&, i](const guff::v1::Frame& f, const client::FrameMeta& m) {
      LoadClient& me = state[i];
      if (!measuring.load()) {  // warm-up (the first second), or the window has closed
        if (!me.counted) me.drops_before = f.drops();
        if (table)
          for (const auto& ch : f.characters()) note_pose_step(me, *table, ch, f.tick(), false);
        return;
      }
      me.counted = true;
      me.drops_now = f.drops();
      bytes.fetch_add(m.wire_bytes);
      pose_bytes.fetch_add(m.wire_pose_bytes);
      uint64_t joints = 0;
      for (const auto& ch : f.characters())
        if (ch.type_index() < type_joints.size()) joints += type_joints[ch.type_index()];
      pose_joints.fetch_add(joints);
      frames_seen.fetch_add(1);
      character_frames.fetch_add(static_cast<uint64_t>(f.characters_size()));
      if (table)
        for (const auto& ch : f.characters()) note_pose_step(me, *table, ch, f.tick(), true);
      if (reference)  // what it shows now, every character
        reference->measure(me.shown, f.tick(), f.sampled_unix_ns(), m.received_unix_ns, &me.errors);
      deferred.fetch_add(static_cast<uint64_t>(f.deferred_id_gaps_size()));
      budget_bits.fetch_add(static_cast<uint64_t>(f.budget_kbps() * 1000.0f));
      me.latencies.push_back(static_cast<double>(m.received_unix_ns - f.sampled_unix_ns()) * 1e-6);
    });
    if (!sub.ok()) return std::fprintf(stderr, "guff load: %s\n", sub.error().message.c_str()), 1;
    subs.push_back(std::move(*sub));
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  measuring = true;
  const auto t0 = Clock::now();
  EventProbe probe(c);  // --event-latency: one more stream and its commands, within the window
  if (o.event_latency && !probe.start(fps, format))
    return std::fprintf(stderr, "guff load: --event-latency: %s\n", probe.result().error.c_str()), 1;
  Progress progress("load", "frames", progress_wanted(stderr_is_tty(), json));
  progress.set_time_limit(seconds);
  while (std::chrono::duration<double>(Clock::now() - t0).count() < seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(250L, static_cast<long>(seconds * 1000.0))));
    progress.update(static_cast<double>(frames_seen.load()));
  }
  progress.finish();
  probe.finish();
  measuring = false;
  if (reference) reference->stop();
  const double window = std::chrono::duration<double>(Clock::now() - t0).count();  // the measured window's length
  guff::v1::ServerInfo info;  // the server's own view of the load, while it is still on
  const bool have_info = c.stub().GetServerInfo(c.context().get(), {}, &info).ok();
  const auto& st = info.stats();
  uint64_t frames = 0, drops = 0, errors = 0;
  std::vector<double> latencies;
  std::vector<double> client_fps;
  uint64_t malformed = 0;
  std::vector<double> pose_steps;
  ReferencePoses::Figures pose_errors;
  uint64_t unsampled = 0;
  for (size_t i = 0; i < n; ++i) {
    grpc::Status s;  // CANCELLED: ours; anything else ended the stream before
    if (o.count_only) {
      s = counters[i]->stop();
      const CountingStream::Figures& got = counters[i]->figures();
      state[i].latencies = got.latencies;
      state[i].drops_before = got.drops_before;
      state[i].drops_now = got.drops_now;
      state[i].counted = got.counted;
      bytes += got.bytes;
      character_frames += got.character_frames;
      malformed += got.malformed;
    } else {
      subs[i]->stop();
      s = subs[i]->last_status();
    }
    if (!s.ok() && s.error_code() != grpc::StatusCode::CANCELLED && errors++ < 5)
      std::fprintf(stderr, "guff load: client %zu: %s (%d)\n", i, s.error_message().c_str(),
                   static_cast<int>(s.error_code()));
    const LoadClient& me = state[i];
    if (me.counted) drops += me.drops_now - std::min(me.drops_now, me.drops_before);
    frames += me.latencies.size();
    pose_steps.insert(pose_steps.end(), me.pose_steps.begin(), me.pose_steps.end());
    pose_errors.display.insert(pose_errors.display.end(), me.errors.display.begin(), me.errors.display.end());
    pose_errors.coding.insert(pose_errors.coding.end(), me.errors.coding.begin(), me.errors.coding.end());
    pose_errors.lag.insert(pose_errors.lag.end(), me.errors.lag.begin(), me.errors.lag.end());
    pose_errors.unresolved += me.errors.unresolved;
    unsampled += me.unsampled;
    latencies.insert(latencies.end(), me.latencies.begin(), me.latencies.end());
    client_fps.push_back(static_cast<double>(me.latencies.size()));
  }
  for (uint32_t id : spawned) {
    guff::v1::DespawnRequest req;
    req.set_id(id);
    guff::v1::DespawnReply reply;
    (void)c.stub().Despawn(c.context().get(), req, &reply);
  }
  const double elapsed = window;
  for (double& f : client_fps) f /= elapsed;
  const double fps_total = static_cast<double>(frames) / elapsed;
  const double mx = latencies.empty() ? 0.0 : *std::max_element(latencies.begin(), latencies.end());
  const double p50 = percentile(latencies, 0.5), p90 = percentile(latencies, 0.9), p99 = percentile(latencies, 0.99);
  const double fps_min = client_fps.empty() ? 0.0 : *std::min_element(client_fps.begin(), client_fps.end());
  const double fps_median = percentile(client_fps, 0.5);
  const double per_character =
      character_frames.load() ? static_cast<double>(bytes.load()) / static_cast<double>(character_frames.load()) : 0.0;
  // The pose bytes as the network carried them (deltas before they were resolved) per joint; the
  // count-only clients do not decode, so they do not say.
  char per_joint_text[32] = "null";
  if (!o.count_only && pose_joints.load() > 0)
    std::snprintf(per_joint_text, sizeof per_joint_text, "%.3f",
                  static_cast<double>(pose_bytes.load()) / static_cast<double>(pose_joints.load()));
  const std::string per_joint = per_joint_text;
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "{\"clients\": %d, \"characters\": %d, \"watch\": %d, \"fps\": %g, \"format\": \"%s\", "
      "\"seconds\": %.2f, \"frames\": %llu, \"frames_per_second\": %.2f, "
      "\"client_fps\": {\"min\": %.2f, \"median\": %.2f}, \"drops\": %llu, \"errors\": %llu, "
      "\"bytes_per_second\": %.0f, \"kbit_per_second_per_client\": %.1f, \"bytes_per_character_frame\": %.1f, "
      "\"bytes_per_joint\": %s, "
      "\"latency_ms\": {\"p50\": %.3f, \"p90\": %.3f, \"p99\": %.3f, \"max\": %.3f}, "
      "\"decoded\": %s, ",
      static_cast<int>(clients), static_cast<int>(characters), static_cast<int>(watch), fps, format_name(format),
      elapsed, static_cast<unsigned long long>(frames), fps_total, fps_min, fps_median,
      static_cast<unsigned long long>(drops), static_cast<unsigned long long>(errors),
      static_cast<double>(bytes.load()) / elapsed,
      clients > 0 ? static_cast<double>(bytes.load()) * 8.0 / 1000.0 / elapsed / static_cast<double>(clients) : 0.0,
      per_character, per_joint.c_str(), p50, p90, p99, mx, o.count_only ? "false" : "true");
  std::string line = buf;
  if (max_kbps > 0) {  // the budget, what the server says the stream took, and the characters left out
    const double per_frame = frames > 0 ? 1.0 / static_cast<double>(frames) : 0.0;
    if (o.count_only)
      std::snprintf(buf, sizeof buf, "\"max_kbps\": %u, \"server_budget_kbps\": null, \"deferred_per_frame\": null, ",
                    max_kbps);
    else
      std::snprintf(buf, sizeof buf, "\"max_kbps\": %u, \"server_budget_kbps\": %.1f, \"deferred_per_frame\": %.2f, ",
                    max_kbps, static_cast<double>(budget_bits.load()) / 1000.0 * per_frame,
                    static_cast<double>(deferred.load()) * per_frame);
    line += buf;
  }
  // World units (the soldier is about 72 tall); lag in ticks.
  line += "\"pose_step\": " + (table ? spread_json(pose_steps) : std::string("null")) + ", ";
  if (table && sampled) line += "\"unsampled\": " + std::to_string(unsampled) + ", ";  // state records not sampled
  if (reference) {
    line += "\"pose_error\": {\"display\": " + spread_json(pose_errors.display) +
            ", \"coding\": " + spread_json(pose_errors.coding) + ", \"lag_ticks\": " + spread_json(pose_errors.lag) +
            ", \"unresolved\": " + std::to_string(pose_errors.unresolved) + "}, ";
    if (!json) {
      const Spread display = spread_of(pose_errors.display), coding = spread_of(pose_errors.coding);
      std::fprintf(
          stderr, "guff load: pose error against the authoritative pose: display mean %.3f p99 %.3f, coding max %.4f\n",
          display.mean, display.p99, coding.max);
    }
  }
  if (o.event_latency) line += event_latency_json(probe.result(), !json);
  std::snprintf(buf, sizeof buf,
                "\"server\": {\"characters\": %u, \"streams\": %u, \"tick_budget_ms\": %.2f, \"world_ms\": %.2f, "
                "\"fan_out_ms\": %.2f, \"late_ticks\": %llu, \"character_cost_us\": %.3f, "
                "\"world_budget_ms\": %.2f}}\n",
                have_info ? st.characters() : 0u, have_info ? st.streams() : 0u, st.tick_budget_ms(), st.world_ms(),
                st.fan_out_ms(), static_cast<unsigned long long>(st.late_ticks()), st.character_cost_us(),
                st.world_budget_ms());
  line += buf;
  std::fputs(line.c_str(), stdout);
  if (malformed > 0)
    std::fprintf(stderr, "guff load: %llu frames did not scan as guff.v1.Frame\n",
                 static_cast<unsigned long long>(malformed));
  return errors == 0 && malformed == 0 ? 0 : 1;
}

}  // namespace

void add_load(CLI::App& app, Command& chosen) {
  {
    auto o = std::make_shared<LoadFlags>();
    CLI::App* cmd = add_command(app, "load",
                                "load generator: frames/s, drops, errors, bytes/s, latency p50/p90/p99/max;\n"
                                "--event-latency: command -> frame latency too;\n"
                                "--watch K: each client watches K characters (spawned, or the server's);\n"
                                "--count-only: frames counted, not decoded (the generator is not the bottleneck);\n"
                                "joint formats: pose_step, how far a character's pose jumps per record (world units)",
                                kOnline);
    add_integer(*cmd, "clients", o->clients, {.lo = 1, .hi = 1000}, "concurrent streams (default 4)", "C");
    add_integer(*cmd, "characters", o->characters, {.lo = 0, .hi = 20000},
                "characters spawned for the run (default 0)");
    add_fps(*cmd, o->fps, "frames per second per client (default 30)");
    add_number(*cmd, "seconds", o->seconds, {.lo = 0, .hi = 600, .lo_open = true}, "the measured window (default 5)",
               "S");
    add_integer(*cmd, "watch", o->watch, {.lo = 0, .hi = 10000, .needs = "a count of characters per client"},
                "characters each client watches (0: all)", "K");
    add_format(*cmd, o->format, "pose format (default quantized)");
    add_integer(*cmd, "max-kbps", o->max_kbps, {.lo = 0, .hi = 1e6, .needs = "0 (none) or 16..1000000 kbit/s"},
                "a bandwidth budget per client (ClientReport.max_kbps; default 0: none); the summary adds\n"
                "max_kbps, server_budget_kbps (Frame.budget_kbps, mean) and deferred_per_frame",
                "KBPS");
    cmd->add_option_function<std::string>(
           "--eye",
           [o](const std::string& text) {
             client::View v;
             if (!parse_point(text, v.eye))
               throw CLI::ValidationError("--eye needs X,Y,Z: three finite numbers within 1e7, got '" + text + "'");
             o->eye = v;
           },
           "with --max-kbps: the eye the budget's priorities are measured from (ClientReport.view,\n"
           "no cone; default none: every character weighs the same)")
        ->type_name("X,Y,Z");
    cmd->add_option(
           "--reference", o->reference,
           "joint formats and state: the same server at another address (on a shaped link: an unshaped path);\n"
           "adds pose_error: each shown character's largest joint distance from the authoritative pose,\n"
           "newest (display) and of its own tick (coding), in world units, and lag_ticks (client/load_reference.h)")
        ->type_name("HOST:PORT");
    add_json(*cmd, o->json, "the summary as JSON (and no progress line)");
    cmd->add_flag("--any-host", o->any_host, "allow a server that is not on loopback");
    cmd->add_flag("--event-latency", o->event_latency,
                  "also measure command -> frame latency (spawn, event, damage, forced state) with a probe\n"
                  "stream of its own; p50/p99 in \"event_latency_ms\" (client/load_probe.h)");
    cmd->add_flag("--count-only", o->count_only,
                  "count frames without decoding them: only each Frame's tick, sample time and drops are read and\n"
                  "its characters counted (client/load_count.h); \"decoded\": false in the output");
    add_server_flags(*cmd, o->server);
    cmd->callback([&chosen, o] { chosen = [o] { return load(*o); }; });
  }
}

}  // namespace guff::cli
