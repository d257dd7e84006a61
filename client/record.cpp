// guff record: a Stream (guff::client::Subscription) written to a recording file; guff replay: a recording read back
// (summary, watch-shaped JSON lines, real-time pacing), every pose decoded. File format: client/recording.h,
// docs/network.md ("Recordings").
#include <grpcpp/grpcpp.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "guff/base/json.h"
#include "guff/client/subscription.h"
#include "guff/v1/guff.grpc.pb.h"
#include "guff/wire/recording.h"
#include "online_common.h"
#include "progress.h"

namespace guff::cli {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kRecordAbout =
    "Writes every Frame of one stream (default 30 fps, format quantized) to FILE, a Guff recording.\n"
    "  Stops after --seconds or --frames, whichever comes first; without either it records until\n"
    "  Ctrl-C (SIGINT/SIGTERM always stop it cleanly). Summary on stderr; --json: summary on stdout.";

constexpr const char* kReplayAbout =
    "Reads a recording back (offline), every pose decoded: by default (--summary) the header (server,\n"
    "  tick rate, types), frames, ticks, duration, poses decoded, per-character state changes; --json\n"
    "  alone: one JSON line per frame as `guff watch --json` prints it. Exit 0 (a truncated tail is a\n"
    "  warning naming the offset), 1 for a malformed recording.";

std::string utc_text(int64_t unix_ns) {
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1000000000);
  std::tm tm{};
  char buf[64];
  if (!gmtime_r(&t, &tm) || std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm) == 0) return "?";
  return buf;
}

std::string interest_text(const guff::v1::ClientReport& r) {
  if (!r.has_interest() || r.interest().has_all()) return "all";
  if (r.interest().has_ids()) {
    std::string s = "ids";
    for (int i = 0; i < r.interest().ids().ids_size(); ++i)
      s += (i ? "," : " ") + std::to_string(r.interest().ids().ids(i));
    return s;
  }
  if (r.interest().has_radius()) {
    const auto& sp = r.interest().radius();
    char buf[128];
    std::snprintf(buf, sizeof buf, "radius %g around (%g, %g, %g)", static_cast<double>(sp.radius()),
                  static_cast<double>(sp.centre().x()), static_cast<double>(sp.centre().y()),
                  static_cast<double>(sp.centre().z()));
    return buf;
  }
  return "all";
}

}  // namespace

struct RecordFlags {
  ServerFlags server;
  double fps = 30, seconds = 0;
  long long frames = 0;
  guff::v1::PoseFormat format = guff::v1::POSE_JOINTS_QUANTIZED;
  std::vector<uint32_t> ids;
  std::string output;
  bool json = false;
};

int record(const RecordFlags& o) {
  const double fps = o.fps, seconds = o.seconds;
  const auto max_frames = static_cast<uint64_t>(o.frames);
  const guff::v1::PoseFormat format = o.format;
  if (format == guff::v1::POSE_STATE) {
    // A state record needs the type's clips to become a pose, and recordings do not hold them yet.
    std::fprintf(stderr,
                 "guff record: --format state cannot be recorded yet (a recording does not hold the clips "
                 "its states need): record joints (--format quantized or delta)\n");
    return 2;
  }
  guff::v1::ClientReport report;
  report.set_fps(fps);
  report.set_format(format);
  for (uint32_t id : o.ids) report.mutable_interest()->mutable_ids()->add_ids(id);
  const std::string& output = o.output;
  const bool json = o.json;

  // SIGINT/SIGTERM are taken by this thread's sigtimedwait below (blocked here, before gRPC and the
  // subscription start their threads, so every thread inherits the mask): the stream is cancelled
  // and the file closed cleanly.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto conn = connect(o.server);
  if (!conn) return 1;
  const client::Connection& c = *conn;
  const std::string& server = o.server.server;
  rec::Header header;
  header.server = server;
  header.request = report;
  if (grpc::Status s = c.stub().GetServerInfo(c.context().get(), {}, &header.info); !s.ok())
    return fail_status("record", s);
  if (grpc::Status s = c.stub().ListTypes(c.context().get(), {}, &header.types); !s.ok())
    return fail_status("record", s);
  header.started_unix_ns = unix_ns_now();
  rec::Writer writer;
  if (!writer.open(output, header)) return std::fprintf(stderr, "guff record: %s\n", writer.error().c_str()), 1;
  if (seconds == 0 && max_frames == 0)
    std::fprintf(stderr, "guff record: recording %s to %s until Ctrl-C (no --seconds or --frames)\n", server.c_str(),
                 output.c_str());

  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::atomic<bool> by_signal{false}, by_time{false}, by_frames{false}, write_failed{false};
  Progress progress("record", "frames", progress_wanted(stderr_is_tty(), json));
  progress.set_time_limit(seconds);
  progress.set_count_limit(static_cast<double>(max_frames));
  // One stream (no reconnect: a recording is one stream's frames), written on the subscription's
  // thread as each frame arrives; these are read here once it has stopped.
  client::SubscribeOptions so;
  so.fps = fps;
  so.format = format;
  if (!o.ids.empty()) so.interest = client::Interest::only(o.ids);
  so.reconnect = false;
  uint64_t first_tick = 0, last_tick = 0, drops = 0;
  auto sub = client::Subscription::start(c, so, [&](const guff::v1::Frame& f, const client::FrameMeta& m) {
    if (by_signal.load() || by_frames.load() || write_failed.load()) return;  // stopping: this frame was in flight
    if (seconds > 0 && Clock::now() >= end) {
      by_time = true;
      return;
    }
    if (!writer.write_frame(f, m.received_unix_ns)) {
      write_failed = true;
      return;
    }
    if (writer.frames() == 1) first_tick = f.tick();
    last_tick = f.tick();
    drops = f.drops();
    progress.update(static_cast<double>(writer.frames()));
    if (max_frames > 0 && writer.frames() >= max_frames) by_frames = true;
  });
  if (!sub.ok()) return std::fprintf(stderr, "guff record: %s\n", sub.error().message.c_str()), 1;
  // Until a bound, a signal, a failed write or the stream's own end.
  const timespec poll{0, 50'000'000};
  while (!by_frames.load() && !write_failed.load() && !by_time.load()) {
    if (sigtimedwait(&stop_signals, nullptr, &poll) > 0) {
      by_signal = true;
      break;
    }
    if (seconds > 0 && Clock::now() >= end) by_time = true;
    if ((*sub)->state() == client::SubscriptionState::kStopped) break;
  }
  (*sub)->stop();
  const grpc::Status status = (*sub)->last_status();
  progress.finish();
  // The mask stays: a signal arriving now is left pending instead of killing the process before the
  // file is closed and the summary printed (the process ends when this returns).
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const bool closed = writer.close();
  if (write_failed || !closed) {
    std::fprintf(stderr, "guff record: %s (%llu complete frames kept)\n", writer.error().c_str(),
                 static_cast<unsigned long long>(writer.frames()));
    return 1;
  }
  const bool ours = by_frames || by_time.load() || by_signal.load();
  const char* stopped = by_frames ? "frames" : by_time.load() ? "seconds" : by_signal.load() ? "signal" : "server";
  std::fprintf(stderr, "guff record: %llu frames, %llu bytes, %.2f s, ticks %llu..%llu -> %s%s\n",
               static_cast<unsigned long long>(writer.frames()), static_cast<unsigned long long>(writer.bytes()),
               elapsed, static_cast<unsigned long long>(first_tick), static_cast<unsigned long long>(last_tick),
               output.c_str(), by_signal.load() ? " (interrupted)" : "");
  if (json) {
    std::string out;
    JsonWriter w(out);
    w.begin_object()
        .field("file", output)
        .field("server", server)
        .field("format", format_name(format))
        .field("fps", fps)
        .field("frames", static_cast<unsigned long long>(writer.frames()))
        .field("bytes", static_cast<unsigned long long>(writer.bytes()))
        .field("seconds", elapsed)
        .field("first_tick", static_cast<unsigned long long>(first_tick))
        .field("last_tick", static_cast<unsigned long long>(last_tick))
        .field("drops", static_cast<unsigned long long>(drops))
        .field("stopped_by", stopped)
        .end_object();
    std::printf("%s\n", out.c_str());
  }
  if (!status.ok() && !(ours && status.error_code() == grpc::StatusCode::CANCELLED)) {
    fail_status("record (stream)", status);
    std::fprintf(stderr, "guff record: the stream ended early; %s holds the %llu frames received\n", output.c_str(),
                 static_cast<unsigned long long>(writer.frames()));
    return 1;
  }
  if (!ours) {
    std::fprintf(stderr, "guff record: the server ended the stream; %s holds the %llu frames received\n",
                 output.c_str(), static_cast<unsigned long long>(writer.frames()));
    return 1;
  }
  return 0;
}

// ---- replay ----------------------------------------------------------------------------------------

namespace {

struct CharacterStats {
  uint32_t type_index = 0;
  uint64_t frames = 0, first_tick = 0, last_tick = 0;
  std::vector<std::pair<uint64_t, uint32_t>> states;  // (tick, state_index) at each change, capped
  uint64_t more_changes = 0;
  bool seen = false;
  uint32_t last_state = 0;
};
constexpr size_t kMaxChangesKept = 10000;

struct ReplayStats {
  uint64_t frames = 0, record_bytes = 0, first_tick = 0, last_tick = 0, drops = 0, backwards_ticks = 0;
  double first_time = 0, last_time = 0;
  uint64_t poses = 0, pose_bytes = 0, joints = 0, vertices = 0;
  std::map<std::string, uint64_t> poses_by_format;
  std::map<uint32_t, CharacterStats> characters;
};

const std::string& name_or(const google::protobuf::RepeatedPtrField<std::string>& v, uint32_t i) {
  static const std::string unknown = "?";
  return i < static_cast<uint32_t>(v.size()) ? v[static_cast<int>(i)] : unknown;
}

void print_text_frame(const guff::v1::Frame& f, const guff::v1::ListTypesReply& types) {
  std::string line;
  char buf[160];
  std::snprintf(buf, sizeof buf, "tick %llu  %.3f s  drops %llu  %d characters",
                static_cast<unsigned long long>(f.tick()), f.server_time(), static_cast<unsigned long long>(f.drops()),
                f.characters_size());
  line += buf;
  for (const auto& ch : f.characters()) {
    const auto& type = types.types(static_cast<int>(ch.type_index()));  // indices checked by the reader
    std::snprintf(buf, sizeof buf, " | %u %s %s %.2f", ch.id(), name_or(type.states(), ch.state_index()).c_str(),
                  name_or(type.sequences(), ch.sequence_index()).c_str(), ch.frame());
    line += buf;
  }
  std::puts(line.c_str());
}

void print_summary_text(const std::string& file, const rec::Reader& reader, const ReplayStats& st,
                        const std::string& tail) {
  const rec::Header& h = reader.header();
  std::printf("%s: Guff recording v%u, %llu bytes, recorded %s from %s\n", file.c_str(), rec::kVersion,
              static_cast<unsigned long long>(reader.file_size()), utc_text(h.started_unix_ns).c_str(),
              h.server.c_str());
  std::printf("  server: guffd %s, tick rate %u Hz, max fps %g, max streams %u, auth %s\n", h.info.version().c_str(),
              h.info.tick_rate_hz(), h.info.max_fps(), h.info.max_streams(),
              h.info.auth_required() ? "required" : "off");
  std::printf("  request: %g fps, format %s, interest %s\n", h.request.fps(), format_name(h.request.format()),
              interest_text(h.request).c_str());
  for (int t = 0; t < h.types.types_size(); ++t) {
    const auto& type = h.types.types(t);
    std::string states, sequences;
    for (const auto& s : type.states()) states += (states.empty() ? "" : " ") + s;
    for (const auto& s : type.sequences()) sequences += (sequences.empty() ? "" : " ") + s;
    std::printf("  type %d %s: %d joints, %u vertices, fps_ref %g\n    states: %s\n    sequences: %s\n", t,
                type.name().c_str(), type.joint_names_size(), type.num_vertices(), type.fps_ref(), states.c_str(),
                sequences.c_str());
  }
  if (st.frames == 0) {
    std::printf("  frames: 0\n");
  } else {
    const double duration = st.last_time - st.first_time;
    std::printf(
        "  frames: %llu (%llu bytes), ticks %llu..%llu, server time %.3f..%.3f s (%.3f s, %.1f frames/s), drops %llu\n",
        static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.record_bytes),
        static_cast<unsigned long long>(st.first_tick), static_cast<unsigned long long>(st.last_tick), st.first_time,
        st.last_time, duration, duration > 0 ? static_cast<double>(st.frames - 1) / duration : 0.0,
        static_cast<unsigned long long>(st.drops));
    if (st.backwards_ticks)
      std::printf("  warning: %llu frames do not advance the tick\n",
                  static_cast<unsigned long long>(st.backwards_ticks));
  }
  std::string formats;
  for (const auto& [name, n] : st.poses_by_format)
    formats += (formats.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  std::printf("  poses: %llu decoded (%s), %llu pose bytes (%.1f per pose), %llu joints, %llu vertices\n",
              static_cast<unsigned long long>(st.poses), formats.empty() ? "-" : formats.c_str(),
              static_cast<unsigned long long>(st.pose_bytes),
              st.poses ? static_cast<double>(st.pose_bytes) / static_cast<double>(st.poses) : 0.0,
              static_cast<unsigned long long>(st.joints), static_cast<unsigned long long>(st.vertices));
  for (const auto& [id, c] : st.characters) {
    const auto& type = h.types.types(static_cast<int>(c.type_index));
    std::string changes;
    for (const auto& [tick, state] : c.states)
      changes += (changes.empty() ? "" : " -> ") + name_or(type.states(), state) + "@" + std::to_string(tick);
    if (c.more_changes) changes += " (+" + std::to_string(c.more_changes) + " more)";
    std::printf("  character %u (%s): %llu frames, ticks %llu..%llu, states %s\n", id, type.name().c_str(),
                static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.first_tick),
                static_cast<unsigned long long>(c.last_tick), changes.c_str());
  }
  if (!tail.empty()) std::printf("  truncated tail: %s\n", tail.c_str());
}

void print_summary_json(const std::string& file, const rec::Reader& reader, const ReplayStats& st,
                        const std::string& tail, uint64_t tail_offset) {
  const rec::Header& h = reader.header();
  std::string out;
  JsonWriter w(out);
  w.begin_object().field("format", "guff.replay.v1").field("file", file).field("version", rec::kVersion);
  w.field("file_bytes", static_cast<unsigned long long>(reader.file_size())).field("server", h.server);
  w.field("recorded_unix_ns", static_cast<long long>(h.started_unix_ns));
  w.key("server_info").begin_object().field("version", h.info.version()).field("tick_rate_hz", h.info.tick_rate_hz());
  w.field("max_fps", h.info.max_fps()).field("max_streams", h.info.max_streams());
  w.field("auth_required", h.info.auth_required()).end_object();
  w.key("request").begin_object().field("fps", h.request.fps()).field("format", format_name(h.request.format()));
  w.field("interest", interest_text(h.request)).end_object();
  w.key("types").begin_array();
  for (const auto& type : h.types.types()) {
    w.begin_object().field("name", type.name()).field("joints", type.joint_names_size());
    w.field("vertices", type.num_vertices()).field("fps_ref", type.fps_ref());
    w.key("states").begin_array();
    for (const auto& s : type.states()) w.value(s);
    w.end_array().key("sequences").begin_array();
    for (const auto& s : type.sequences()) w.value(s);
    w.end_array().end_object();
  }
  w.end_array();
  w.field("frames", static_cast<unsigned long long>(st.frames));
  w.field("frame_bytes", static_cast<unsigned long long>(st.record_bytes));
  w.field("first_tick", static_cast<unsigned long long>(st.first_tick));
  w.field("last_tick", static_cast<unsigned long long>(st.last_tick));
  w.field("ticks_increasing", st.backwards_ticks == 0);
  w.field("first_server_time", st.first_time).field("last_server_time", st.last_time);
  w.field("duration_seconds", st.frames ? st.last_time - st.first_time : 0.0);
  w.field("drops", static_cast<unsigned long long>(st.drops));
  w.key("poses").begin_object().field("decoded", static_cast<unsigned long long>(st.poses));
  w.field("bytes", static_cast<unsigned long long>(st.pose_bytes));
  w.field("joints_decoded", static_cast<unsigned long long>(st.joints));
  w.field("vertices_decoded", static_cast<unsigned long long>(st.vertices));
  w.key("by_format").begin_object();
  for (const auto& [name, n] : st.poses_by_format) w.field(name, static_cast<unsigned long long>(n));
  w.end_object().end_object();
  w.key("characters").begin_array();
  for (const auto& [id, c] : st.characters) {
    const auto& type = h.types.types(static_cast<int>(c.type_index));
    w.begin_object()
        .field("id", id)
        .field("type", type.name())
        .field("frames", static_cast<unsigned long long>(c.frames));
    w.field("first_tick", static_cast<unsigned long long>(c.first_tick));
    w.field("last_tick", static_cast<unsigned long long>(c.last_tick));
    w.key("states").begin_array();
    for (const auto& [tick, state] : c.states)
      w.begin_object()
          .field("tick", static_cast<unsigned long long>(tick))
          .field("state", name_or(type.states(), state))
          .end_object();
    w.end_array().field("more_changes", static_cast<unsigned long long>(c.more_changes)).end_object();
  }
  w.end_array();
  w.field("truncated", !tail.empty());
  w.key("truncated_at");
  if (tail.empty()) w.null();
  else w.value(static_cast<unsigned long long>(tail_offset));
  w.end_object();
  std::printf("%s\n", out.c_str());
}

}  // namespace

struct ReplayFlags {
  std::string file;
  bool json = false, realtime = false, summary = false, strict = false;
};

int replay(const ReplayFlags& o) {
  const bool json = o.json, realtime = o.realtime, strict = o.strict;
  if (realtime && o.summary)
    return fail("guff replay", "--realtime paces per-frame output; it does not combine with --summary");
  const bool summary = o.summary || (!json && !realtime);
  const std::string& file = o.file;
  rec::Reader reader;
  if (!reader.open(file)) return std::fprintf(stderr, "guff replay: %s\n", reader.error().c_str()), 1;
  const rec::Header& h = reader.header();
  ReplayStats st;
  rec::FrameRecord r;
  rec::DecodedPose pose;
  std::string why;
  const auto start = Clock::now();
  // Progress only where the pacing makes a replay long (and not under the JSON lines).
  Progress progress("replay", "frames", realtime && progress_wanted(stderr_is_tty(), json));
  const bool stdout_tty = isatty(STDOUT_FILENO) == 1;
  rec::Reader::Next n;
  while ((n = reader.next(r)) == rec::Reader::Next::kFrame) {
    const guff::v1::Frame& f = r.frame;
    if (st.frames == 0) {
      st.first_tick = f.tick();
      st.first_time = f.server_time();
    } else if (f.tick() <= st.last_tick) {
      ++st.backwards_ticks;
    }
    ++st.frames;
    st.record_bytes += r.size;
    st.last_tick = f.tick();
    st.last_time = f.server_time();
    st.drops = f.drops();
    for (const auto& ch : f.characters()) {
      const auto& type = h.types.types(static_cast<int>(ch.type_index()));
      if (!rec::decode_pose(type, ch, pose, why)) {
        std::fprintf(stderr, "guff replay: %s: offset %llu: frame %llu (tick %llu), character %u: %s\n", file.c_str(),
                     static_cast<unsigned long long>(r.offset), static_cast<unsigned long long>(st.frames - 1),
                     static_cast<unsigned long long>(f.tick()), ch.id(), why.c_str());
        return 1;
      }
      if (ch.format() != guff::v1::POSE_NONE) {
        ++st.poses;
        st.pose_bytes += ch.pose().size();
        st.joints += pose.joints.size();
        st.vertices += pose.vertices.size();
        ++st.poses_by_format[format_name(ch.format())];
      }
      CharacterStats& c = st.characters[ch.id()];
      if (!c.seen || c.last_state != ch.state_index() || c.type_index != ch.type_index()) {
        if (c.states.size() < kMaxChangesKept) c.states.emplace_back(f.tick(), ch.state_index());
        else ++c.more_changes;
      }
      if (!c.seen) c.first_tick = f.tick();
      c.seen = true;
      c.type_index = ch.type_index();
      c.last_state = ch.state_index();
      c.last_tick = f.tick();
      ++c.frames;
    }
    if (summary) continue;
    if (realtime) {
      const double ahead = f.server_time() - st.first_time;
      if (ahead > 0)
        std::this_thread::sleep_until(
            start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(ahead)));
    }
    if (stdout_tty) progress.clear();  // the line would share the terminal with the frames
    if (json) {
      const double latency_ms = static_cast<double>(r.received_unix_ns - f.sampled_unix_ns()) * 1e-6;
      std::fputs(frame_json_line(f, h.types, latency_ms).c_str(), stdout);
    } else {
      print_text_frame(f, h.types);
    }
    if (realtime) {
      std::fflush(stdout);
      progress.update(static_cast<double>(st.frames), reader.file_size() ? static_cast<double>(reader.offset()) /
                                                                               static_cast<double>(reader.file_size())
                                                                         : -1.0);
    }
  }
  progress.finish();
  if (n == rec::Reader::Next::kError) return std::fprintf(stderr, "guff replay: %s\n", reader.error().c_str()), 1;
  std::string tail;
  if (n == rec::Reader::Next::kTruncated) {
    tail = reader.error();
    std::fprintf(stderr, "guff replay: %s: %s after %llu frames at offset %llu: %s\n", strict ? "error" : "warning",
                 "truncated tail", static_cast<unsigned long long>(st.frames),
                 static_cast<unsigned long long>(reader.offset()), tail.c_str());
    if (strict) return 1;
  }
  if (summary) {
    if (json) print_summary_json(file, reader, st, tail, reader.offset());
    else print_summary_text(file, reader, st, tail);
  }
  return 0;
}

void add_record(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<RecordFlags>();
  CLI::App* cmd = add_command(app, "record", kRecordAbout, kOnline);
  add_fps(*cmd, o->fps, "frames per second asked for (default 30)");
  add_format(*cmd, o->format,
             "pose format: none|local|model|quantized|delta|vertices|vertices16 (default quantized; not state)");
  add_ids(*cmd, o->ids, "record only these characters");
  add_seconds(*cmd, o->seconds, "stop after S seconds");
  add_integer(*cmd, "frames", o->frames,
              {.lo = 1, .hi = 4294967295.0, .needs = "a positive count", .must = "a positive count"},
              "stop after N frames");
  add_json(*cmd, o->json, "the summary as JSON on stdout (and no progress line)");
  add_output(*cmd, o->output, "the recording to write");
  add_server_flags(*cmd, o->server);
  cmd->callback([&chosen, o] { chosen = [o] { return record(*o); }; });
}

void add_replay(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<ReplayFlags>();
  CLI::App* cmd = add_command(app, "replay", kReplayAbout, kOnline);
  when_missing(cmd->add_option("FILE", o->file, "the recording")->required(), "expected a recording FILE");
  cmd->add_flag("--summary", o->summary, "header, frames, ticks, poses, state changes (the default without --json)");
  add_json(*cmd, o->json, "one JSON line per frame; with --summary the summary as one JSON object");
  cmd->add_flag("--realtime", o->realtime, "per-frame output paced by the frames' server_time");
  cmd->add_flag("--strict", o->strict, "a truncated last record is an error (exit 1) instead of a warning");
  cmd->callback([&chosen, o] { chosen = [o] { return replay(*o); }; });
}

}  // namespace guff::cli
