// guff record / guff replay end to end (the real guffd and guff binaries) and the recording format
// (client/recording.h) against truncation, corruption and garbage.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "guff/wire/pose_codec.h"
#include "guff/wire/recording.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

using Stream = grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>;

uint32_t spawn_soldier(guff::v1::Guff::Stub& stub, const std::string& state) {
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  req.set_state(state);
  guff::v1::SpawnReply reply;
  const grpc::Status s = stub.Spawn(context(5).get(), req, &reply);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return reply.id();
}

grpc::Status force_state(guff::v1::Guff::Stub& stub, uint32_t id, const std::string& state) {
  guff::v1::CommandRequest req;
  req.mutable_force_state()->set_id(id);
  req.mutable_force_state()->set_state(state);
  guff::v1::CommandReply reply;
  return stub.Command(context(5).get(), req, &reply);
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char ch : s) n += ch == '\n';
  return n;
}

// Every frame of a recording read in process; fails the test on a malformed file.
struct Loaded {
  rec::Header header;
  std::vector<rec::FrameRecord> frames;
  rec::Reader::Next end = rec::Reader::Next::kError;
  std::string error;
};
Loaded load(const std::string& path) {
  Loaded l;
  rec::Reader r;
  if (!r.open(path)) {
    l.error = r.error();
    return l;
  }
  l.header = r.header();
  rec::FrameRecord f;
  while ((l.end = r.next(f)) == rec::Reader::Next::kFrame) l.frames.push_back(f);
  if (l.end != rec::Reader::Next::kEnd) l.error = r.error();
  return l;
}

// Where "key": (any spacing) starts its value in a JSON text, or npos.
size_t json_value_at(const std::string& text, const std::string& key) {
  const auto at = text.find("\"" + key + "\":");
  if (at == std::string::npos) return at;
  size_t v = at + key.size() + 3;
  while (v < text.size() && text[v] == ' ') ++v;
  return v;
}
// The number at "key" (the first occurrence), or -1.
double json_number(const std::string& text, const std::string& key) {
  const size_t v = json_value_at(text, key);
  return v == std::string::npos ? -1 : std::stod(text.substr(v));
}
// Whether the first "key" holds exactly `value` (JSON text: "\"frames\"", true, null).
bool json_is(const std::string& text, const std::string& key, const std::string& value) {
  const size_t v = json_value_at(text, key);
  return v != std::string::npos && text.compare(v, value.size(), value) == 0;
}

// A fixed, server-free recording: a two-joint type and a few frames, for the malformed-input tests.
rec::Header tiny_header() {
  rec::Header h;
  h.server = "127.0.0.1:1";
  h.started_unix_ns = 1'700'000'000'000'000'000;
  h.info.set_version("0.1.0");
  h.info.set_tick_rate_hz(60);
  auto* t = h.types.add_types();
  t->set_name("stick");
  t->set_fps_ref(24);
  for (int j = 0; j < 2; ++j) {
    t->add_joint_names(j ? "tip" : "root");
    t->add_parents(j - 1);
    for (float v : {0.0f, 0.0f, static_cast<float>(j), 0.0f, 0.0f, 0.0f, 1.0f}) t->add_bind_local(v);
  }
  t->add_states("idle");
  t->add_states("walk");
  t->add_sequences("idle");
  h.request.set_fps(30);
  h.request.set_format(guff::v1::POSE_LOCAL_F32);
  return h;
}
guff::v1::Frame tiny_frame(uint64_t tick) {
  guff::v1::Frame f;
  f.set_tick(tick);
  f.set_server_time(static_cast<double>(tick) / 60.0);
  f.set_sampled_unix_ns(1'700'000'000'000'000'000 + static_cast<int64_t>(tick) * 16'666'667);
  auto* c = f.add_characters();
  c->set_id(7);
  c->set_state_index(tick >= 4 ? 1 : 0);
  c->set_format(guff::v1::POSE_LOCAL_F32);
  std::vector<Transform> pose(2);
  pose[1].translation = Vec3(0.0f, 0.0f, 1.0f);
  pose[1].rotation =
      Quat(std::cos(0.1f * static_cast<float>(tick)), 0.0f, 0.0f, std::sin(0.1f * static_cast<float>(tick)));
  net::encode_joints_f32(pose, *c->mutable_pose());
  return f;
}
// Writes the tiny recording with `frames` frames; returns each frame record's offset (and the end).
std::vector<uint64_t> write_tiny(const std::string& path, int frames) {
  rec::Writer w;
  EXPECT_TRUE(w.open(path, tiny_header())) << w.error();
  std::vector<uint64_t> offsets;
  for (int i = 0; i < frames; ++i) {
    offsets.push_back(w.bytes());
    EXPECT_TRUE(w.write_frame(tiny_frame(static_cast<uint64_t>(i + 1)), 1'700'000'000'000'000'000 + i * 1'000'000))
        << w.error();
  }
  offsets.push_back(w.bytes());
  EXPECT_TRUE(w.close()) << w.error();
  return offsets;
}

// A raw record (kind, payload) with a correct CRC, as the writer frames it.
std::string raw_record(uint32_t kind, const std::string& payload, int64_t ns = 0) {
  std::string r;
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) r.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  };
  u32(kind);
  u32(static_cast<uint32_t>(payload.size()));
  for (int i = 0; i < 8; ++i) r.push_back(static_cast<char>((static_cast<uint64_t>(ns) >> (8 * i)) & 0xffu));
  u32(rec::crc32(payload.data(), payload.size(), rec::crc32(r.data(), r.size())));
  return r + payload;
}

void put_u32_at(std::string& s, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + static_cast<size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

// ---- end to end ------------------------------------------------------------------------------------

TEST(RecordE2e, QuantizedRecordingReplaysAndDecodesLikeTheLiveStream) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  const uint32_t id = spawn_soldier(*stub, "patrol");
  ASSERT_NE(id, 0u);
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &types).ok());
  const auto& soldier = types.types(0);
  const auto joints = static_cast<size_t>(soldier.joint_names_size());
  ASSERT_GT(joints, 10u);

  // A live stream with the same settings, collected while the recording runs.
  std::mutex mu;
  std::map<uint64_t, guff::v1::CharacterFrame> live;
  auto live_ctx = context(60);
  auto live_stub = server.stub();
  std::unique_ptr<Stream> live_stream = live_stub->Stream(live_ctx.get());
  auto r = report(30, guff::v1::POSE_JOINTS_QUANTIZED);
  r.mutable_interest()->mutable_ids()->add_ids(id);
  ASSERT_TRUE(live_stream->Write(r));
  std::thread live_reader([&] {
    guff::v1::Frame f;
    while (live_stream->Read(&f))
      for (const auto& c : f.characters())
        if (c.id() == id) {
          std::lock_guard lock(mu);
          live[f.tick()] = c;
        }
  });

  const std::string dir = temp_dir("record");
  const std::string file = dir + "/soldier.guffrec";
  const std::string guff = bin_path("guff");
  constexpr int kFrames = 45;
  std::string out, err;
  int rc = -1;
  std::thread recorder([&] {
    rc = run_command(guff + " record --server " + server.address() + " --fps 30 --format quantized --ids " +
                         std::to_string(id) + " --frames " + std::to_string(kFrames) + " --json -o " + file,
                     &out, &err);
  });
  // Once the recording has a few frames, force a state change it must capture (the recording
  // runs on for 40 more frames, 80 server ticks).
  const bool started = wait_until([&] {
    rec::Reader probe;
    rec::FrameRecord fr;
    int n = 0;
    if (probe.open(file))
      while (probe.next(fr) == rec::Reader::Next::kFrame) ++n;
    return n >= 5;
  });
  EXPECT_TRUE(started) << "the recording had fewer than 5 frames after 60 s";
  ASSERT_TRUE(force_state(*stub, id, "attack").ok());
  recorder.join();
  live_ctx->TryCancel();
  live_reader.join();
  (void)live_stream->Finish();
  ASSERT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("guff record: 45 frames"), std::string::npos) << err;
  EXPECT_EQ(json_number(out, "frames"), kFrames) << out;
  EXPECT_TRUE(json_is(out, "stopped_by", "\"frames\"")) << out;
  EXPECT_TRUE(json_is(out, "format", "\"quantized\"")) << out;

  // In process: the header describes the server, every frame decodes, and each pose equals the live
  // stream's at the same tick (both are the server's one encoding per tick and format).
  const Loaded l = load(file);
  ASSERT_EQ(l.end, rec::Reader::Next::kEnd) << l.error;
  ASSERT_EQ(l.frames.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(l.header.server, server.address());
  EXPECT_EQ(l.header.info.tick_rate_hz(), 60u);
  ASSERT_EQ(l.header.types.types_size(), 1);
  EXPECT_EQ(l.header.types.types(0).SerializeAsString(), soldier.SerializeAsString());
  EXPECT_EQ(l.header.request.format(), guff::v1::POSE_JOINTS_QUANTIZED);
  // The recording is the 30 fps stream the server sent: a frame on every second tick (any frame
  // lost to a slow reader accounted for by the drops it carries).
  std::vector<FrameMark> marks;
  for (const auto& fr : l.frames) marks.push_back({fr.frame.tick(), fr.frame.drops()});
  EXPECT_TRUE(on_frame_grid(marks, 2));
  int compared = 0;
  std::vector<std::string> states;
  uint64_t last_tick = 0;
  for (const auto& fr : l.frames) {
    EXPECT_GT(fr.frame.tick(), last_tick);
    last_tick = fr.frame.tick();
    ASSERT_EQ(fr.frame.characters_size(), 1);
    const auto& c = fr.frame.characters(0);
    EXPECT_EQ(c.id(), id);
    EXPECT_EQ(c.format(), guff::v1::POSE_JOINTS_QUANTIZED);
    states.push_back(soldier.states(static_cast<int>(c.state_index())));
    rec::DecodedPose pose;
    std::string why;
    ASSERT_TRUE(rec::decode_pose(l.header.types.types(0), c, pose, why)) << why;
    ASSERT_EQ(pose.joints.size(), joints);
    for (const auto& j : pose.joints) {
      const Quat& q = j.rotation;
      EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0f, 1e-3f);
    }
    std::lock_guard lock(mu);
    const auto it = live.find(fr.frame.tick());
    if (it == live.end()) continue;
    ++compared;
    EXPECT_EQ(it->second.pose(), c.pose()) << "tick " << fr.frame.tick();
    EXPECT_EQ(it->second.state_index(), c.state_index()) << "tick " << fr.frame.tick();
    rec::DecodedPose live_pose;
    ASSERT_TRUE(rec::decode_pose(soldier, it->second, live_pose, why)) << why;
    for (size_t j = 0; j < joints; ++j) {
      EXPECT_EQ(live_pose.joints[j].rotation, pose.joints[j].rotation);
      EXPECT_EQ(live_pose.joints[j].translation, pose.joints[j].translation);
    }
  }
  EXPECT_GE(compared, kFrames / 2) << "the live stream overlapped too few of the recorded ticks";
  // Spawned in patrol, which ends after one walk cycle (then idle), so the first recorded state
  // depends on how many ticks passed before the recording began; the attack was forced after its
  // fifth frame, so the recording starts in another state and then shows the attack.
  const std::string first = states.front();
  EXPECT_TRUE(first == "patrol" || first == "idle") << first;
  EXPECT_NE(std::find(states.begin(), states.end(), "attack"), states.end());

  // replay --json: one watch-shaped line per frame, the same ticks and states.
  ASSERT_EQ(run_command(guff + " replay --json " + file, &out, &err), 0) << err;
  ASSERT_EQ(count_lines(out), kFrames) << out;
  size_t at = 0;
  for (size_t i = 0; i < l.frames.size(); ++i) {
    const size_t eol = out.find('\n', at);
    const std::string line = out.substr(at, eol - at);
    at = eol + 1;
    EXPECT_EQ(static_cast<uint64_t>(json_number(line, "tick")), l.frames[i].frame.tick()) << line;
    EXPECT_NE(line.find("\"state\": \"" + states[i] + "\""), std::string::npos) << line;
    EXPECT_NE(line.find("\"id\": " + std::to_string(id)), std::string::npos) << line;
    EXPECT_EQ(json_number(line, "pose_bytes"), static_cast<double>(l.frames[i].frame.characters(0).pose().size()));
    EXPECT_GE(json_number(line, "latency_ms"), 0.0) << line;
    for (const char* key :
         {"\"server_time\": ", "\"drops\": ", "\"bytes\": ", "\"sequence\": ", "\"clock\": ", "\"position\": ["})
      EXPECT_NE(line.find(key), std::string::npos) << key << " in " << line;
  }

  // replay --summary --json: the counts and the state changes.
  ASSERT_EQ(run_command(guff + " replay --summary --json " + file, &out, &err), 0) << err;
  EXPECT_EQ(json_number(out, "frames"), kFrames) << out;
  EXPECT_EQ(json_number(out, "decoded"), kFrames) << out;
  EXPECT_EQ(json_number(out, "joints_decoded"), static_cast<double>(kFrames * joints)) << out;
  EXPECT_EQ(json_number(out, "first_tick"), static_cast<double>(l.frames.front().frame.tick())) << out;
  EXPECT_EQ(json_number(out, "last_tick"), static_cast<double>(l.frames.back().frame.tick())) << out;
  EXPECT_TRUE(json_is(out, "ticks_increasing", "true")) << out;
  EXPECT_TRUE(json_is(out, "truncated", "false")) << out;
  EXPECT_TRUE(json_is(out, "truncated_at", "null")) << out;
  const auto before = out.find("\"state\":\"" + first + "\""), attack = out.find("\"state\":\"attack\"");
  ASSERT_NE(before, std::string::npos) << out;
  ASSERT_NE(attack, std::string::npos) << out;
  EXPECT_LT(before, attack);
  // The human summary names the server, the type and the change.
  ASSERT_EQ(run_command(guff + " replay " + file, &out, &err), 0) << err;
  for (const std::string& key :
       std::vector<std::string>{"Guff recording v1", "tick rate 60 Hz",
                                "type 0 soldier: " + std::to_string(joints) + " joints", "frames: 45", "45 quantized",
                                "character " + std::to_string(id) + " (soldier)", "patrol@", "-> attack@"})
    EXPECT_NE(out.find(key), std::string::npos) << key << " in " << out;
  EXPECT_EQ(server.stop(), 0);
}

// --seconds bounds a recording by the client's clock, so what is asserted is what that bound
// implies whatever the machine's load: the recorder ran at least the bound, the frames it kept
// are the 20 fps stream on the server's grid, and they span no more server time than the
// recording lasted. Replay pacing is checked on a synthetic recording with known server times.
TEST(RecordE2e, SecondsBoundRealtimeReplayAndTheSummaryLine) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  ASSERT_NE(spawn_soldier(*stub, "idle"), 0u);
  const std::string dir = temp_dir("record");
  const std::string file = dir + "/one-second.guffrec";
  const std::string guff = bin_path("guff");
  std::string out, err;
  ASSERT_EQ(run_command(guff + " record --server " + server.address() + " --fps 20 --format none --seconds 1 -o " +
                            file,
                        &out, &err),
            0)
      << err;
  EXPECT_TRUE(out.empty()) << out;  // the summary goes to stderr without --json
  EXPECT_NE(err.find("guff record: "), std::string::npos) << err;
  EXPECT_NE(err.find(" bytes, "), std::string::npos) << err;
  EXPECT_NE(err.find(" -> " + file), std::string::npos) << err;
  EXPECT_EQ(err.find("(interrupted)"), std::string::npos) << err;
  const Loaded l = load(file);
  ASSERT_EQ(l.end, rec::Reader::Next::kEnd) << l.error;
  ASSERT_GE(l.frames.size(), 2u) << err;
  for (const auto& fr : l.frames) {
    ASSERT_EQ(fr.frame.characters_size(), 1);
    EXPECT_TRUE(fr.frame.characters(0).pose().empty());
  }
  // "N frames, B bytes, E s, ticks A..B -> FILE": the counts are the file's, the time is at least
  // the bound.
  const std::string summary = std::to_string(l.frames.size()) + " frames, ";
  const auto at = err.find(summary);
  ASSERT_NE(at, std::string::npos) << err;
  const auto secs_at = err.find(" bytes, ", at);
  ASSERT_NE(secs_at, std::string::npos) << err;
  const double elapsed = std::stod(err.substr(secs_at + 8));
  EXPECT_GE(elapsed, 1.0) << err;
  EXPECT_NE(err.find("ticks " + std::to_string(l.frames.front().frame.tick()) + ".." +
                     std::to_string(l.frames.back().frame.tick())),
            std::string::npos)
      << err;
  // 20 fps on the 60 Hz server: every third tick.
  std::vector<FrameMark> marks;
  for (const auto& fr : l.frames) marks.push_back({fr.frame.tick(), fr.frame.drops()});
  EXPECT_TRUE(on_frame_grid(marks, 3));
  // The server never runs ahead of the clock (it catches up at most 100 ms after a stall), so the
  // recorded span of server time is at most the recording's duration and that catch-up.
  const double span = l.frames.back().frame.server_time() - l.frames.front().frame.server_time();
  EXPECT_NEAR(span, static_cast<double>(l.frames.back().frame.tick() - l.frames.front().frame.tick()) / 60.0, 1e-9);
  EXPECT_LE(span, elapsed + 0.1 + 2.0 / 60.0) << err;

  // --realtime waits for each frame's server time: a synthetic recording whose frames are 0.5 s
  // apart takes at least its 1.5 s span, and prints every frame.
  const std::string paced = dir + "/paced.guffrec";
  {
    rec::Writer w;
    ASSERT_TRUE(w.open(paced, tiny_header())) << w.error();
    for (uint64_t tick : {30u, 60u, 90u, 120u}) ASSERT_TRUE(w.write_frame(tiny_frame(tick), 0)) << w.error();
    ASSERT_TRUE(w.close()) << w.error();
  }
  using Clock = std::chrono::steady_clock;
  const auto t1 = Clock::now();
  ASSERT_EQ(run_command("timeout 60 " + guff + " replay --realtime --json " + paced, &out, &err), 0)
      << "a 1.5 s replay did not finish within the 60 s guard: " << err;
  const double replayed = std::chrono::duration<double>(Clock::now() - t1).count();
  EXPECT_GE(replayed, 1.5);
  EXPECT_EQ(count_lines(out), 4);
  // Without --realtime it does not wait: a recording spanning an hour of server time replays well
  // within the 60 s guard (timeout's status 124 would say it waited).
  const std::string hour = dir + "/hour.guffrec";
  {
    rec::Writer w;
    ASSERT_TRUE(w.open(hour, tiny_header())) << w.error();
    for (uint64_t tick : {1u, 108'000u, 216'000u}) ASSERT_TRUE(w.write_frame(tiny_frame(tick), 0)) << w.error();
    ASSERT_TRUE(w.close()) << w.error();
  }
  ASSERT_EQ(run_command("timeout 60 " + guff + " replay --json " + hour, &out, &err), 0) << err;
  EXPECT_EQ(count_lines(out), 3);
  // And the live recording replays in real time too, one line per frame.
  const auto t2 = Clock::now();
  ASSERT_EQ(run_command("timeout 60 " + guff + " replay --realtime --json " + file, &out, &err), 0) << err;
  EXPECT_GE(std::chrono::duration<double>(Clock::now() - t2).count(), span);
  EXPECT_EQ(count_lines(out), static_cast<int>(l.frames.size()));
  EXPECT_EQ(server.stop(), 0);
}

// Runs `guff record` without bounds as a child, waits for a few frames, then signals it.
pid_t start_recorder(const std::string& server, const std::string& file) {
  const std::string bin = bin_path("guff");
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) dup2(devnull, 2);
    execl(bin.c_str(), bin.c_str(), "record", "--server", server.c_str(), "--fps", "60", "-o", file.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}
// The frames in `file` once it holds at least n, or what it holds after the 60 s hang guard.
size_t wait_for_frames(const std::string& file, size_t n) {
  size_t got = 0;
  wait_until([&] {
    rec::Reader probe;
    rec::FrameRecord fr;
    got = 0;
    if (probe.open(file))
      while (probe.next(fr) == rec::Reader::Next::kFrame) ++got;
    return got >= n;
  });
  return got;
}
// The child's exit status (128 + signal when killed), or -1 when it has not exited within the
// 60 s hang guard (then it is killed).
int wait_exit(pid_t pid) {
  int status = 0, code = -1;
  if (wait_until([&] {
        if (waitpid(pid, &status, WNOHANG) != pid) return false;
        code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return true;
      }))
    return code;
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

TEST(RecordE2e, SigintEndsAnUnboundedRecordingCleanlyAndSigkillLeavesAReadablePrefix) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  ASSERT_NE(spawn_soldier(*stub, "patrol"), 0u);
  const std::string dir = temp_dir("record");
  const std::string guff = bin_path("guff");
  std::string out, err;

  const std::string clean = dir + "/sigint.guffrec";
  const pid_t a = start_recorder(server.address(), clean);
  ASSERT_GT(a, 0);
  EXPECT_GE(wait_for_frames(clean, 5), 5u);
  kill(a, SIGINT);
  EXPECT_EQ(wait_exit(a), 0);
  const Loaded l = load(clean);
  EXPECT_EQ(l.end, rec::Reader::Next::kEnd) << l.error;  // no partial record after a clean stop
  EXPECT_GE(l.frames.size(), 5u);
  ASSERT_EQ(run_command(guff + " replay --summary " + clean, &out, &err), 0) << err;
  EXPECT_EQ(err.find("truncated"), std::string::npos) << err;

  const std::string killed = dir + "/sigkill.guffrec";
  const pid_t b = start_recorder(server.address(), killed);
  ASSERT_GT(b, 0);
  EXPECT_GE(wait_for_frames(killed, 5), 5u);
  kill(b, SIGKILL);
  EXPECT_EQ(wait_exit(b), 128 + SIGKILL);
  const Loaded k = load(killed);
  EXPECT_TRUE(k.end == rec::Reader::Next::kEnd || k.end == rec::Reader::Next::kTruncated) << k.error;
  EXPECT_GE(k.frames.size(), 5u);
  EXPECT_EQ(run_command(guff + " replay --summary " + killed, &out, &err), 0) << err;
  EXPECT_NE(out.find("frames: " + std::to_string(k.frames.size())), std::string::npos) << out;
  EXPECT_EQ(server.stop(), 0);
}

TEST(RecordCli, BadFlagsAndUnreachableServerExitOneWithAMessage) {
  const std::string guff = bin_path("guff");
  const std::string dir = temp_dir("record");
  std::string out, err;
  const std::pair<std::string, std::string> cases[] = {
      {"record --frames 3", "-o FILE is required"},
      {"record --frames 3 --format bogus -o " + dir + "/x", "--format is none|local"},
      {"record --frames 0 -o " + dir + "/x", "--frames must be a positive count, got 0"},
      {"record --frames many -o " + dir + "/x", "--frames needs a positive count"},
      {"record --fps -5 --frames 3 -o " + dir + "/x", "--fps must be in (0, 1000]"},
      {"record --seconds soon -o " + dir + "/x", "--seconds needs a number"},
      {"record --seconds 0 -o " + dir + "/x", "--seconds must be a positive"},
      {"record --ids 1,x --frames 3 -o " + dir + "/x", "bad --ids"},
      {"record --bogus -o " + dir + "/x", "unknown option --bogus"},
      {"record --frames 3 extra -o " + dir + "/x", "unexpected argument 'extra'"},
      {"replay", "expected a recording FILE"},
      {"replay a b", "guff replay: unexpected argument 'b'"},
      {"replay " + dir + "/x --nope", "unknown option --nope"},
      {"replay " + dir + "/x --realtime --summary", "does not combine with --summary"},
      {"replay " + dir + "/missing.guffrec", "cannot open"},
      {"replay " + dir, "not a regular file"},
  };
  for (const auto& [cmd, message] : cases) {
    EXPECT_EQ(run_command(guff + " " + cmd, &out, &err), 1) << cmd;
    EXPECT_NE(err.find(message), std::string::npos) << cmd << ": " << err;
  }
  // No server on this port: the error is the connection's and no file is created.
  EXPECT_EQ(run_command(guff + " record --server 127.0.0.1:1 --timeout 2 --frames 3 -o " + dir + "/none.guffrec", &out,
                        &err),
            1);
  EXPECT_NE(err.find("guff record: unavailable"), std::string::npos) << err;
  struct stat st {};
  EXPECT_NE(stat((dir + "/none.guffrec").c_str(), &st), 0);
  ASSERT_EQ(run_command(guff + " record --help", &out, &err), 0);
  EXPECT_NE(out.find("until\n  Ctrl-C"), std::string::npos) << out;
  ASSERT_EQ(run_command(guff + " help", &out, &err), 0);
  EXPECT_NE(out.find("record ["), std::string::npos);
  EXPECT_NE(out.find("replay FILE"), std::string::npos);
}

// ---- the file format -------------------------------------------------------------------------------

TEST(RecordFile, RoundTripKeepsEveryMessageAndTimestamp) {
  const std::string path = temp_dir("recfile") + "/tiny.guffrec";
  const auto offsets = write_tiny(path, 6);
  const Loaded l = load(path);
  ASSERT_EQ(l.end, rec::Reader::Next::kEnd) << l.error;
  EXPECT_EQ(l.header.server, "127.0.0.1:1");
  EXPECT_EQ(l.header.started_unix_ns, 1'700'000'000'000'000'000);
  EXPECT_EQ(l.header.info.SerializeAsString(), tiny_header().info.SerializeAsString());
  EXPECT_EQ(l.header.types.SerializeAsString(), tiny_header().types.SerializeAsString());
  EXPECT_EQ(l.header.request.SerializeAsString(), tiny_header().request.SerializeAsString());
  ASSERT_EQ(l.frames.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(l.frames[i].frame.SerializeAsString(), tiny_frame(i + 1).SerializeAsString());
    EXPECT_EQ(l.frames[i].received_unix_ns, 1'700'000'000'000'000'000 + static_cast<int64_t>(i) * 1'000'000);
    EXPECT_EQ(l.frames[i].offset, offsets[i]);
    EXPECT_EQ(l.frames[i].size, offsets[i + 1] - offsets[i]);
    rec::DecodedPose pose;
    std::string why;
    ASSERT_TRUE(rec::decode_pose(l.header.types.types(0), l.frames[i].frame.characters(0), pose, why)) << why;
    EXPECT_EQ(pose.joints.size(), 2u);
  }
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(static_cast<uint64_t>(st.st_size), offsets.back());
  // The layout is the documented one: magic, version 1, flags 0, then the server-address record.
  const std::string bytes = read_file(path);
  EXPECT_EQ(bytes.substr(0, 8), std::string("GUFFREC\0", 8));
  EXPECT_EQ(bytes.substr(8, 8), std::string("\x01\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(bytes.substr(16, 8), std::string("\x01\0\0\0\x0b\0\0\0", 8));
  EXPECT_EQ(bytes.substr(36, 11), "127.0.0.1:1");
  EXPECT_EQ(rec::crc32("123456789", 9), 0xCBF43926u);  // the CRC-32 check value
}

TEST(RecordFile, EveryTruncationKeepsTheCompleteFramesOrFailsInTheHeader) {
  const std::string dir = temp_dir("recfile");
  const std::string path = dir + "/tiny.guffrec";
  const auto offsets = write_tiny(path, 4);
  const std::string bytes = read_file(path);
  const std::string cut = dir + "/cut.guffrec";
  for (size_t len = 0; len < bytes.size(); ++len) {
    write_file(cut, bytes.substr(0, len));
    rec::Reader r;
    if (len < offsets[0]) {
      ASSERT_FALSE(r.open(cut)) << len;
      EXPECT_NE(r.error().find(cut + ": offset "), std::string::npos) << r.error();
      EXPECT_NE(r.error().find("truncated header"), std::string::npos) << len << ": " << r.error();
      continue;
    }
    ASSERT_TRUE(r.open(cut)) << len << ": " << r.error();
    size_t complete = 0;
    while (complete + 1 < offsets.size() && offsets[complete + 1] <= len) ++complete;
    rec::FrameRecord f;
    size_t n = 0;
    rec::Reader::Next next;
    while ((next = r.next(f)) == rec::Reader::Next::kFrame) ++n;
    EXPECT_EQ(n, complete) << len;
    if (len == offsets[complete]) {
      EXPECT_EQ(next, rec::Reader::Next::kEnd) << len << ": " << r.error();
    } else {
      ASSERT_EQ(next, rec::Reader::Next::kTruncated) << len << ": " << r.error();
      EXPECT_NE(r.error().find(": offset " + std::to_string(offsets[complete]) + ": truncated record"),
                std::string::npos)
          << r.error();
      EXPECT_NE(r.error().find("after " + std::to_string(complete) + " complete frames"), std::string::npos)
          << r.error();
    }
  }
  // Through the binary: a header cut is an error, a mid-record cut a warning with the offset (exit 0),
  // an error with --strict.
  const std::string guff = bin_path("guff");
  std::string out, err;
  for (size_t len : {size_t{0}, size_t{5}, size_t{12}, size_t{16}, size_t{30}, static_cast<size_t>(offsets[0] - 1)}) {
    write_file(cut, bytes.substr(0, len));
    EXPECT_EQ(run_command(guff + " replay " + cut, &out, &err), 1) << len;
    EXPECT_NE(err.find(cut + ": offset "), std::string::npos) << err;
    EXPECT_NE(err.find("truncated header"), std::string::npos) << err;
  }
  write_file(cut, bytes.substr(0, offsets[0]));
  ASSERT_EQ(run_command(guff + " replay " + cut, &out, &err), 0) << err;
  EXPECT_NE(out.find("frames: 0"), std::string::npos) << out;
  for (size_t len : {static_cast<size_t>(offsets[2] + 7), static_cast<size_t>(offsets[2] + 30),
                     static_cast<size_t>(offsets[3] - 1)}) {
    write_file(cut, bytes.substr(0, len));
    ASSERT_EQ(run_command(guff + " replay --summary --json " + cut, &out, &err), 0) << len << ": " << err;
    EXPECT_NE(err.find("warning: truncated tail after 2 frames at offset " + std::to_string(offsets[2])),
              std::string::npos)
        << err;
    EXPECT_EQ(json_number(out, "frames"), 2) << out;
    EXPECT_EQ(json_number(out, "truncated_at"), static_cast<double>(offsets[2])) << out;
    ASSERT_EQ(run_command(guff + " replay --json " + cut, &out, &err), 0) << err;
    EXPECT_EQ(count_lines(out), 2);
    EXPECT_EQ(run_command(guff + " replay --strict " + cut, &out, &err), 1) << len;
    EXPECT_NE(err.find("error: truncated tail after 2 frames"), std::string::npos) << err;
  }
}

TEST(RecordFile, GarbageAndCorruptRecordsAreErrorsNamingFileAndOffset) {
  const std::string dir = temp_dir("recfile");
  const std::string path = dir + "/tiny.guffrec";
  const auto offsets = write_tiny(path, 3);
  const std::string good = read_file(path);
  const std::string bad = dir + "/bad.guffrec";
  const std::string guff = bin_path("guff");
  auto expect_error = [&](const std::string& bytes, const std::string& offset_and_message, const char* what) {
    write_file(bad, bytes);
    std::string out, err;
    EXPECT_EQ(run_command(guff + " replay " + bad, &out, &err), 1) << what;
    EXPECT_NE(err.find("guff replay: " + bad + ": offset " + offset_and_message), std::string::npos)
        << what << ": " << err;
    EXPECT_EQ(run_command(guff + " replay --json " + bad, &out, &err), 1) << what;
  };
  expect_error("this is not a recording at all, just text\n", "0: not a Guff recording", "garbage");
  expect_error(std::string(4096, '\xff'), "0: not a Guff recording", "0xff");
  std::string s = good;
  put_u32_at(s, 8, 2);
  expect_error(s, "8: unsupported recording version 2", "version");
  s = good;
  put_u32_at(s, 12, 1);
  expect_error(s, "12: unknown header flags 1", "flags");
  s = good;
  put_u32_at(s, offsets[1] + 4, 0x7fffffffu);
  expect_error(s, std::to_string(offsets[1] + 4) + ": record length 2147483647 exceeds the 67108864-byte limit",
               "length");
  s = good;
  s[offsets[1] + 30] = static_cast<char>(s[offsets[1] + 30] ^ 0x40);
  expect_error(s, std::to_string(offsets[1]) + ": Frame record of ", "payload bit flip");
  EXPECT_NE(read_file(bad).size(), 0u);
  s = good;
  put_u32_at(s, offsets[2], 9);
  expect_error(s, std::to_string(offsets[2]) + ": unknown record kind 9", "kind");
  s = good.substr(0, offsets[1]) + raw_record(5, "\xff\xff\xff\xff") + good.substr(offsets[1]);
  expect_error(s, std::to_string(offsets[1]) + ": Frame record 1 (4 bytes) is not a valid guff.v1.Frame", "parse");
  s = good.substr(0, offsets[0]) + raw_record(2, "") + good.substr(offsets[0]);
  expect_error(s, std::to_string(offsets[0]) + ": expected a Frame record, found a ServerInfo record", "kind order");
  guff::v1::Frame f = tiny_frame(9);
  f.mutable_characters(0)->set_state_index(5);
  s = good + raw_record(5, f.SerializeAsString());
  expect_error(s, std::to_string(offsets[3]) + ": frame 3 (tick 9): character 7 has state_index 5", "state index");
  f = tiny_frame(9);
  f.mutable_characters(0)->set_type_index(1);
  s = good + raw_record(5, f.SerializeAsString());
  expect_error(s, std::to_string(offsets[3]) + ": frame 3 (tick 9): character 7 has type_index 1", "type index");
  // A pose that does not decode against the type is an error of replay (which decodes every pose).
  f = tiny_frame(9);
  f.mutable_characters(0)->mutable_pose()->resize(27);
  write_file(bad, good + raw_record(5, f.SerializeAsString()));
  std::string out, err;
  EXPECT_EQ(run_command(guff + " replay " + bad, &out, &err), 1);
  EXPECT_NE(err.find(bad + ": offset " + std::to_string(offsets[3]) +
                     ": frame 3 (tick 9), character 7: 27-byte float32"),
            std::string::npos)
      << err;
  // A bad header record (a ListTypesReply that does not parse; a type whose bind pose is short).
  const std::string pre = good.substr(0, 16);
  const std::string server_rec = raw_record(1, "h:1"), info_rec = raw_record(2, "");
  expect_error(pre + server_rec + info_rec + raw_record(3, "\x0a\xff\xff\xff"),
               std::to_string(16 + server_rec.size() + info_rec.size()) + ": the ListTypesReply record", "types parse");
  guff::v1::ListTypesReply types = tiny_header().types;
  types.mutable_types(0)->mutable_bind_local()->RemoveLast();
  expect_error(pre + server_rec + info_rec + raw_record(3, types.SerializeAsString()) + raw_record(4, ""),
               std::to_string(16 + server_rec.size() + info_rec.size()) +
                   ": type 0 (\"stick\") lists 2 joints but 2 parents and 13 bind floats",
               "bind");
  expect_error(pre + info_rec, "16: expected the server address record, found a ServerInfo record", "order");
}

}  // namespace
}  // namespace guff::test
