// guffd's HTTP server and WebSocket end to end (server/http_server.h, web_stream.h; docs/viewer.md):
// the real guffd with --http on a free port, a WebSocket client speaking web_protocol.h, and real
// gRPC stubs to compare with: the browser gets what a gRPC client gets.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "guff/wire/joints_delta_codec.h"
#include "net/net_support.h"
#include "net/web_support.h"
#include "web_stream.h"

namespace guff::test {
namespace {

using web_net::http::verb;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string write_tokens(const std::string& tag, const std::string& text) {
  const std::string path = temp_dir(tag) + "/tokens";
  std::ofstream(path) << text;
  return path;
}

TEST(WebViewer, ServedWithTheDemoAndOffWhenAsked) {
  {
    Guffd server({"--demo", "--http", "127.0.0.1:0"});
    ASSERT_GT(server.port(), 0);
    EXPECT_GT(server.http_port(), 0);
    EXPECT_EQ(server.viewer_url(), "http://127.0.0.1:" + std::to_string(server.http_port()) + "/");
    EXPECT_EQ(server.stop(), 0);
  }
  {  // --demo alone serves it too (at the gRPC port + 1, or a free one when that is taken)
    Guffd server({"--demo"});
    EXPECT_GT(server.http_port(), 0);
    EXPECT_EQ(http_request(server.http_port(), "/guff").status, 426);
  }
  {
    Guffd server({"--demo", "--http", "off"});
    ASSERT_GT(server.port(), 0);
    EXPECT_EQ(server.http_port(), 0);
  }
  {
    Guffd server({});
    ASSERT_GT(server.port(), 0);
    EXPECT_EQ(server.http_port(), 0);  // without the demo, only when asked
  }
}

TEST(WebViewer, ServesTheViewerFilesAndNothingElse) {
  Guffd server({"--http", "127.0.0.1:0"});
  ASSERT_GT(server.http_port(), 0);
  const int port = server.http_port();
  // The build puts the bundled viewer at <bin>/../share/guff/web when node and npm were there.
  const std::string index = std::string(GUFF_BIN_DIR) + "/../share/guff/web/index.html";
  const HttpReply root = http_request(port, "/");
  if (std::filesystem::exists(index)) {
    EXPECT_EQ(root.status, 200);
    EXPECT_EQ(root.body, read_file(index));
    EXPECT_EQ(root.content_type, "text/html; charset=utf-8");
    const HttpReply head = http_request(port, "/index.html", verb::head);
    EXPECT_EQ(head.status, 200);
    EXPECT_TRUE(head.body.empty());
  } else {
    EXPECT_EQ(root.status, 404);
    EXPECT_NE(root.body.find("serves no viewer"), std::string::npos) << root.body;
  }
  for (const char* bad : {"/../CMakeCache.txt", "/..%2fCMakeCache.txt", "/nothing.js", "//etc/passwd"})
    EXPECT_EQ(http_request(port, bad).status, 404) << bad;
  EXPECT_EQ(http_request(port, "/", verb::post).status, 405);
  EXPECT_EQ(http_request(port, "/guff").status, 426);  // only as a WebSocket
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, CallsGetWhatGrpcGets) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  ASSERT_GT(server.http_port(), 0);
  auto stub = server.stub();
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));

  guff::v1::ListTypesReply grpc_types, web_types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &grpc_types).ok());
  const WebMessage listed = web.call(1, "ListTypes", guff::v1::ListTypesRequest());
  ASSERT_EQ(listed.code, 0u) << listed.message;
  ASSERT_TRUE(web_types.ParseFromString(listed.payload));
  EXPECT_EQ(web_types.SerializeAsString(), grpc_types.SerializeAsString());

  // Refusals: the same code and message as gRPC's.
  guff::v1::SpawnRequest spawn;
  spawn.set_type("soldier");
  spawn.set_state("dancing");
  guff::v1::SpawnReply unused;
  grpc::Status grpc_refused = stub->Spawn(context().get(), spawn, &unused);
  const WebMessage refused = web.call(2, "Spawn", spawn);
  EXPECT_EQ(refused.code, static_cast<uint32_t>(grpc::StatusCode::NOT_FOUND));
  EXPECT_EQ(refused.code, static_cast<uint32_t>(grpc_refused.error_code()));
  EXPECT_EQ(refused.message, grpc_refused.error_message());
  guff::v1::CommandRequest no_hits;
  no_hits.mutable_damage()->set_id(1);
  const WebMessage invalid = web.call(3, "Command", no_hits);
  EXPECT_EQ(invalid.code, static_cast<uint32_t>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(invalid.message, "hits must be in 1..1000");
  EXPECT_EQ(web.call(4, "NoSuchMethod", guff::v1::ListTypesRequest()).code,
            static_cast<uint32_t>(grpc::StatusCode::UNIMPLEMENTED));
  EXPECT_EQ(web.call(5, "Stream", guff::v1::ClientReport()).code,
            static_cast<uint32_t>(grpc::StatusCode::INVALID_ARGUMENT));

  // A command through the WebSocket acts on the world: damage puts a soldier in 'shot'.
  guff::v1::SpawnRequest fresh;
  fresh.set_type("soldier");
  fresh.mutable_position()->set_x(3000.0f);  // far from the demo's enemy
  guff::v1::SpawnReply spawned;
  const WebMessage made = web.call(6, "Spawn", fresh);
  ASSERT_EQ(made.code, 0u) << made.message;
  ASSERT_TRUE(spawned.ParseFromString(made.payload));
  guff::v1::CommandRequest damage;
  damage.mutable_damage()->set_id(spawned.id());
  damage.mutable_damage()->set_hits(1);
  ASSERT_EQ(web.call(7, "Command", damage).code, 0u);
  EXPECT_TRUE(wait_until([&] {
    guff::v1::Snapshot snap;
    if (!stub->GetSnapshot(context().get(), {}, &snap).ok()) return false;
    for (const auto& c : snap.characters())
      if (c.id() == spawned.id()) return c.state() == "shot" || c.state() == "death";
    return false;
  }));
  web.close();
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, TheStreamIsOneMoreStreamOfTheRegistry) {
  Guffd server({"--demo", "--http", "127.0.0.1:0", "--max-streams", "1"});
  ASSERT_GT(server.http_port(), 0);
  auto stub = server.stub();
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));
  ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_JOINTS_QUANTIZED)));
  std::vector<FrameMark> marks;
  guff::v1::Frame f;
  while (marks.size() < 31 && web.read_frame(f)) {
    marks.push_back({f.tick(), f.drops()});
    ASSERT_EQ(f.characters_size(), 12);
    EXPECT_EQ(f.characters(0).format(), guff::v1::POSE_JOINTS_QUANTIZED);
    EXPECT_EQ(f.fps(), 30.0);
  }
  ASSERT_EQ(marks.size(), 31u);
  EXPECT_TRUE(on_frame_grid(marks, 2));  // 60 Hz ticks, a frame every second one
  // It counts in max_streams: a gRPC stream now is one too many.
  guff::v1::ServerInfo info;
  ASSERT_TRUE(stub->GetServerInfo(context().get(), {}, &info).ok());
  EXPECT_EQ(info.stats().streams(), 1u);
  auto ctx = context(10);
  auto grpc_stream = stub->Stream(ctx.get());
  grpc_stream->Write(report(30));
  guff::v1::Frame none;
  EXPECT_FALSE(grpc_stream->Read(&none));
  EXPECT_EQ(grpc_stream->Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // A new rate takes effect within a frame, like a gRPC stream's report.
  ASSERT_TRUE(web.send(report_bytes(15, guff::v1::POSE_JOINTS_QUANTIZED)));
  marks.clear();
  while (marks.size() < 16 && web.read_frame(f))
    if (f.fps() == 15.0) marks.push_back({f.tick(), f.drops()});
  ASSERT_EQ(marks.size(), 16u);
  EXPECT_TRUE(on_frame_grid(marks, 4));  // 15 fps: every fourth tick
  web.close();
  EXPECT_EQ(server.stop(), 0);
}

// The viewer acknowledges every delta frame (docs/network.md "Acknowledgements"): a burst of plain
// acknowledgements, far more than the reports that may wait, replaces one another instead of
// ending the stream, and the frames after it are deltas against the acknowledged frame.
TEST(WebViewer, PlainAcknowledgementsCoalesceAndBringDeltas) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  ASSERT_GT(server.http_port(), 0);
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));
  ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_JOINTS_QUANTIZED_DELTA)));
  guff::v1::Frame f;
  ASSERT_TRUE(web.read_frame(f));
  ASSERT_EQ(f.characters_size(), 12);
  const auto deltas_in = [](const guff::v1::Frame& frame) {
    size_t n = 0;
    for (const auto& c : frame.characters()) {
      net::JointsRecordHeader h;
      EXPECT_TRUE(net::read_joints_record_header(c.pose(), h));
      n += h.delta ? 1 : 0;
    }
    return n;
  };
  EXPECT_EQ(deltas_in(f), 0u) << "nothing acknowledged yet";
  guff::v1::ClientReport ack;
  ack.set_ack_tick(f.tick());
  const std::string ack_message = web::report(ack.SerializeAsString());
  for (int i = 0; i < 125 * server::kMaxReportsWaiting; ++i) ASSERT_TRUE(web.send(ack_message));
  size_t frames = 0, with_deltas = 0;
  while (frames < 20) {
    auto m = web.read();  // not read_frame: a STREAM_END must end the loop, not be skipped
    ASSERT_TRUE(m) << "the socket closed";
    ASSERT_NE(m->kind, web::Kind::kStreamEnd) << "the stream ended: " << m->message;
    if (m->kind != web::Kind::kFrame) continue;
    ASSERT_TRUE(f.ParseFromString(m->payload));
    ++frames;
    if (deltas_in(f) == 12u) ++with_deltas;
  }
  EXPECT_EQ(frames, 20u) << "the stream went on";
  EXPECT_GT(with_deltas, 0u) << "the acknowledged frame became the baseline";
  web.close();
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, BadReportsEndTheStreamWithGrpcsStatus) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));
  ASSERT_TRUE(web.send(report_bytes(-5, guff::v1::POSE_NONE)));
  auto end = web.read_kind(web::Kind::kStreamEnd);
  ASSERT_TRUE(end);
  EXPECT_EQ(end->code, static_cast<uint32_t>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(end->message, "fps must be a finite number in (0, 1000], got -5.000000");
  // The socket stays: the next report opens a new stream.
  ASSERT_TRUE(web.send(report_bytes(60, guff::v1::POSE_NONE)));
  guff::v1::Frame f;
  EXPECT_TRUE(web.read_frame(f));
  EXPECT_EQ(f.characters_size(), 12);
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, TokensAreCheckedLikeGrpcs) {
  const std::string tokens = write_tokens("web-tokens", "web-secret\n");
  Guffd server({"--demo", "--http", "127.0.0.1:0", "--token-file", tokens});
  ASSERT_GT(server.http_port(), 0);
  {
    WebClient web;
    ASSERT_EQ(web.connect(server.http_port()), "");
    ASSERT_TRUE(web.send(web::hello("wrong")));
    const WebMessage refused = web.call(1, "ListTypes", guff::v1::ListTypesRequest());
    EXPECT_EQ(refused.code, static_cast<uint32_t>(grpc::StatusCode::UNAUTHENTICATED));
    EXPECT_EQ(refused.message, "unknown token");
    ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_NONE)));
    auto end = web.read_kind(web::Kind::kStreamEnd);
    ASSERT_TRUE(end);
    EXPECT_EQ(end->code, static_cast<uint32_t>(grpc::StatusCode::UNAUTHENTICATED));
  }
  {
    WebClient web;
    ASSERT_EQ(web.connect(server.http_port()), "");
    ASSERT_TRUE(web.send(web::hello("")));  // no token: as a gRPC call without metadata
    const WebMessage refused = web.call(1, "GetServerInfo", guff::v1::GetServerInfoRequest());
    EXPECT_EQ(refused.code, static_cast<uint32_t>(grpc::StatusCode::UNAUTHENTICATED));
    EXPECT_EQ(refused.message, "missing 'authorization: Bearer <token>' metadata");
  }
  {
    WebClient web;
    ASSERT_EQ(web.connect(server.http_port()), "");
    ASSERT_TRUE(web.send(web::hello("web-secret")));
    const WebMessage info = web.call(1, "GetServerInfo", guff::v1::GetServerInfoRequest());
    ASSERT_EQ(info.code, 0u) << info.message;
    guff::v1::ServerInfo parsed;
    ASSERT_TRUE(parsed.ParseFromString(info.payload));
    EXPECT_TRUE(parsed.auth_required());
    ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_NONE)));
    guff::v1::Frame f;
    EXPECT_TRUE(web.read_frame(f));
  }
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, ProtocolViolationsCloseTheSocket) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  const int port = server.http_port();
  {  // the first message must be the HELLO
    WebClient web;
    ASSERT_EQ(web.connect(port), "");
    ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_NONE)));
    EXPECT_FALSE(web.read());
    EXPECT_EQ(web.close_code(), 1008);
    EXPECT_EQ(web.close_reason(), "the first message must be HELLO (the token)");
  }
  {
    WebClient web;
    ASSERT_EQ(web.connect(port), "");
    ASSERT_TRUE(web.send_text("hello"));
    EXPECT_FALSE(web.read());
    EXPECT_EQ(web.close_code(), 1008);
  }
  {
    WebClient web;
    ASSERT_EQ(web.connect(port), "");
    ASSERT_TRUE(web.send(std::string(1, '\x01') + "tab\there"));  // not printable: no metadata can carry it
    EXPECT_FALSE(web.read());
    EXPECT_EQ(web.close_code(), 1008);
  }
  {  // a page of another origin cannot open it; the page's own can
    WebClient other;
    EXPECT_NE(other.connect(port, "http://evil.example"), "");
    const HttpReply refused = upgrade_request(port, "/guff", "http://evil.example");
    EXPECT_EQ(refused.status, 403);
    EXPECT_EQ(refused.body, "cross-origin WebSocket refused (Origin http://evil.example)\n");
    WebClient same;
    EXPECT_EQ(same.connect(port, "http://127.0.0.1:" + std::to_string(port)), "");
  }
  {
    WebClient elsewhere;
    EXPECT_NE(elsewhere.connect(port, "", "/other"), "");
    EXPECT_EQ(upgrade_request(port, "/other", "").status, 403);
  }
  // Still serving.
  WebClient web;
  ASSERT_EQ(web.connect(port), "");
  ASSERT_TRUE(web.send(web::hello("")));
  EXPECT_EQ(web.call(1, "ListTypes", guff::v1::ListTypesRequest()).code, 0u);
  EXPECT_EQ(server.stop(), 0);
}

// Shots live one tick in the world; GetSnapshot keeps the last few seconds' for the viewer to draw.
TEST(WebViewer, SnapshotKeepsRecentShots) {
  Guffd server({});
  auto stub = server.stub();
  guff::v1::SpawnRequest spawn;
  spawn.set_type("soldier");
  spawn.mutable_position()->set_x(5000.0f);
  guff::v1::SpawnReply soldier;
  ASSERT_TRUE(stub->Spawn(context().get(), spawn, &soldier).ok());
  guff::v1::CommandRequest add;
  add.mutable_add_entity()->mutable_position()->set_x(4700.0f);
  add.mutable_add_entity()->mutable_position()->set_z(40.0f);
  guff::v1::CommandReply added;
  ASSERT_TRUE(stub->Command(context().get(), add, &added).ok());
  guff::v1::Snapshot before;
  ASSERT_TRUE(stub->GetSnapshot(context().get(), {}, &before).ok());
  EXPECT_EQ(before.shots_size(), 0);
  for (int i = 0; i < 2; ++i) {
    guff::v1::CommandRequest fire;
    fire.mutable_fire()->set_shooter(added.entity());
    fire.mutable_fire()->mutable_origin()->set_x(4700.0f);
    fire.mutable_fire()->mutable_origin()->set_z(40.0f);
    fire.mutable_fire()->mutable_direction()->set_x(i == 0 ? 1.0f : -1.0f);  // the second one misses
    guff::v1::CommandReply fired_reply;
    ASSERT_TRUE(stub->Command(context().get(), fire, &fired_reply).ok());
  }
  guff::v1::Snapshot snap;
  ASSERT_TRUE(wait_until([&] { return stub->GetSnapshot(context().get(), {}, &snap).ok() && snap.shots_size() == 2; }));
  const auto& hit = snap.shots(0);
  EXPECT_EQ(hit.shooter(), added.entity());
  EXPECT_EQ(hit.hit(), soldier.id());
  EXPECT_GT(hit.distance(), 200.0f);
  EXPECT_LT(hit.distance(), 300.0f);
  EXPECT_EQ(hit.origin().x(), 4700.0f);
  EXPECT_EQ(hit.origin().z(), 40.0f);
  EXPECT_LE(hit.tick(), snap.tick());
  EXPECT_GT(hit.tick(), before.tick());
  EXPECT_EQ(snap.shots(1).hit(), 0u);
  // Three seconds later (180 ticks at 60 Hz) they are gone.
  const uint64_t fired = hit.tick();
  ASSERT_TRUE(
      wait_until([&] { return stub->GetSnapshot(context().get(), {}, &snap).ok() && snap.tick() > fired + 200; }));
  EXPECT_EQ(snap.shots_size(), 0);
  EXPECT_EQ(server.stop(), 0);
}

// A browser that stops reading: frames drop at the registry (counted in Frame.drops, on the tick
// grid) and the server's memory stays bounded, as for a stalled gRPC reader.
TEST(WebViewer, StalledBrowserDropsFramesAndKeepsMemoryBounded) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  ASSERT_GT(server.http_port(), 0);
  auto stub = server.stub();
  const auto server_tick = [&] {
    guff::v1::ServerInfo info;
    return stub->GetServerInfo(context().get(), {}, &info).ok() ? info.stats().tick() : 0;
  };
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));
  ASSERT_TRUE(web.send(report_bytes(60, guff::v1::POSE_VERTICES_F32)));  // ~690 kB a frame
  guff::v1::Frame f;
  ASSERT_TRUE(web.read_frame(f));
  EXPECT_EQ(f.drops(), 0u);
  const uint64_t first_tick = f.tick();
  // Stop reading for 180 ticks (~120 MB offered), then measure.
  uint64_t from = server_tick();
  ASSERT_TRUE(wait_until([&] { return server_tick() >= from + 30; }));
  const long rss_before = server.rss_kib();
  from = server_tick();
  ASSERT_TRUE(wait_until([&] { return server_tick() >= from + 180; }));
  const long rss_after = server.rss_kib();
  EXPECT_LT(rss_after - rss_before, 48 * 1024) << rss_before << " -> " << rss_after << " KiB";
  // Reading again: the frames are the tick grid's with the lost ones counted exactly.
  std::vector<FrameMark> marks = {{first_tick, 0}};
  while (marks.size() < 40 && web.read_frame(f)) marks.push_back({f.tick(), f.drops()});
  ASSERT_EQ(marks.size(), 40u);
  uint64_t lost = 0;
  EXPECT_TRUE(on_frame_grid(marks, 1, &lost));
  EXPECT_GT(lost, 100u);
  std::printf("[ stalled browser: server RSS %ld -> %ld KiB, %llu frames dropped ]\n", rss_before, rss_after,
              static_cast<unsigned long long>(lost));
  EXPECT_EQ(server.stop(), 0);
}

TEST(WebViewer, ShutdownEndsTheBrowsersStreams) {
  Guffd server({"--demo", "--http", "127.0.0.1:0"});
  WebClient web;
  ASSERT_EQ(web.connect(server.http_port()), "");
  ASSERT_TRUE(web.send(web::hello("")));
  ASSERT_TRUE(web.send(report_bytes(60, guff::v1::POSE_JOINTS_QUANTIZED)));
  guff::v1::Frame f;
  ASSERT_TRUE(web.read_frame(f));
  EXPECT_EQ(server.stop(SIGTERM, 20.0), 0);
  // The socket ends (with the stream's UNAVAILABLE first when it made it out before the close).
  for (;;) {
    auto m = web.read();
    if (!m) break;
    if (m->kind == web::Kind::kStreamEnd) {
      EXPECT_EQ(m->code, static_cast<uint32_t>(grpc::StatusCode::UNAVAILABLE));
    }
  }
}

}  // namespace
}  // namespace guff::test
