// Status codes against the real guffd: requests and stream reports that do not parse get
// INVALID_ARGUMENT with a message (issue 13 (4): UNIMPLEMENTED / a stream ending OK before),
// every limit's message quotes the limit, ServerStats is right before the first tick after a
// snapshot is loaded, health needs no token and reflection is offered only without tokens.
#include <grpcpp/generic/generic_stub.h>

#include <fstream>
#include <future>
#include <string>
#include <vector>

#include "net/net_support.h"

namespace guff::test {
namespace {

using grpc::StatusCode;

// Bytes that are no protobuf message: field 1, length-delimited, 5 bytes long, then only 2.
const std::string kGarbage(
    "\x0a\x05"
    "ab",
    4);

std::string bytes_of(const grpc::ByteBuffer& b) {
  std::vector<grpc::Slice> slices;
  (void)b.Dump(&slices);
  std::string s;
  for (const grpc::Slice& x : slices) s.append(reinterpret_cast<const char*>(x.begin()), x.size());
  return s;
}

// A unary call of `method` ("/guff.v1.Guff/Spawn") with raw request bytes.
grpc::Status raw_unary(const Guffd& server, const std::string& method, const std::string& request,
                       const std::string& token = "") {
  grpc::GenericStub stub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::Slice slice(request);
  grpc::ByteBuffer in(&slice, 1), out;
  auto ctx = context(5, token);
  std::promise<grpc::Status> done;
  stub.UnaryCall(ctx.get(), method, grpc::StubOptions(), &in, &out,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  return done.get_future().get();
}

// A bidi streaming call of `method` that writes `messages` (raw bytes), closes its side and reads
// every reply until the server ends the call.
struct RawStream {
  grpc::Status status;
  std::vector<std::string> replies;
};
RawStream raw_bidi(const Guffd& server, const std::string& method, const std::vector<std::string>& messages,
                   const std::string& token = "") {
  grpc::GenericStub stub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  auto ctx = context(20, token);
  RawStream r;
  // One operation in flight at a time: each is waited for before the next starts.
  auto done = [&cq] {
    void* tag = nullptr;
    bool ok = false;
    return cq.Next(&tag, &ok) && ok;
  };
  auto call = stub.PrepareCall(ctx.get(), method, &cq);
  call->StartCall(nullptr);
  if (done()) {
    for (const std::string& m : messages) {
      grpc::Slice slice(m);
      grpc::ByteBuffer buf(&slice, 1);
      call->Write(buf, nullptr);
      if (!done()) break;
    }
    call->WritesDone(nullptr);
    (void)done();
    for (;;) {
      grpc::ByteBuffer out;
      call->Read(&out, nullptr);
      if (!done()) break;
      r.replies.push_back(bytes_of(out));
    }
  }
  call->Finish(&r.status, nullptr);
  (void)done();
  cq.Shutdown();
  void* tag = nullptr;
  bool ok = false;
  while (cq.Next(&tag, &ok)) {
  }
  return r;
}

std::string serialized(const google::protobuf::Message& m) { return m.SerializeAsString(); }

// The methods that take one request: the unary ones and DownloadSnapshot (server streaming; a
// unary call of it at the wire level is one request, and a refusal is a status without replies).
const std::vector<std::pair<std::string, std::string>>& unary_methods() {
  // (method, its request type).
  static const std::vector<std::pair<std::string, std::string>> methods = {
      {"GetServerInfo", "guff.v1.GetServerInfoRequest"},
      {"ListTypes", "guff.v1.ListTypesRequest"},
      {"GetTypeAssets", "guff.v1.GetTypeAssetsRequest"},
      {"Spawn", "guff.v1.SpawnRequest"},
      {"Despawn", "guff.v1.DespawnRequest"},
      {"Command", "guff.v1.CommandRequest"},
      {"GetSnapshot", "guff.v1.GetSnapshotRequest"},
      {"DownloadSnapshot", "guff.v1.DownloadSnapshotRequest"},
  };
  return methods;
}

TEST(StatusCodes, UnparseableUnaryRequestsAreInvalidArgumentWithAMessage) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  for (const auto& [method, type] : unary_methods()) {
    const grpc::Status s = raw_unary(server, "/guff.v1.Guff/" + method, kGarbage);
    EXPECT_EQ(s.error_code(), StatusCode::INVALID_ARGUMENT) << method << ": " << s.error_message();
    EXPECT_EQ(s.error_message(), "the request does not parse as " + type + " (protobuf wire format)") << method;
  }
  // A proto3 string that is not UTF-8 does not parse either.
  guff::v1::SpawnRequest spawn;
  spawn.set_type("soldier");
  std::string bad_utf8 = serialized(spawn);
  bad_utf8.back() = '\xff';
  EXPECT_EQ(raw_unary(server, "/guff.v1.Guff/Spawn", bad_utf8).error_code(), StatusCode::INVALID_ARGUMENT);
  // The same bytes, well formed, are served.
  EXPECT_TRUE(raw_unary(server, "/guff.v1.Guff/Spawn", serialized(spawn)).ok());
  EXPECT_TRUE(raw_unary(server, "/guff.v1.Guff/GetServerInfo", "").ok());
  EXPECT_EQ(server.stop(), 0);
}

TEST(StatusCodes, UnparseableRequestsWithoutATokenAreUnauthenticatedFirst) {
  const std::string dir = temp_dir("status-auth");
  std::ofstream(dir + "/tokens") << "status-token-0123456789\n";
  Guffd server({"--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  for (const auto& [method, type] : unary_methods()) {
    EXPECT_EQ(raw_unary(server, "/guff.v1.Guff/" + method, kGarbage).error_code(), StatusCode::UNAUTHENTICATED)
        << method;
    EXPECT_EQ(raw_unary(server, "/guff.v1.Guff/" + method, kGarbage, "status-token-0123456789").error_code(),
              StatusCode::INVALID_ARGUMENT)
        << method;
  }
  EXPECT_EQ(server.stop(), 0);
}

TEST(StatusCodes, UnparseableReportEndsTheStreamInvalidArgument) {
  Guffd server({"--demo", "--demo-soldiers", "1"});
  ASSERT_GT(server.port(), 0);
  // As the first report, and after a good one (the stream is serving frames by then).
  for (const auto& messages :
       {std::vector<std::string>{kGarbage}, std::vector<std::string>{serialized(report(30)), kGarbage}}) {
    const RawStream r = raw_bidi(server, "/guff.v1.Guff/Stream", messages);
    EXPECT_EQ(r.status.error_code(), StatusCode::INVALID_ARGUMENT) << r.status.error_message();
    EXPECT_EQ(r.status.error_message(), "a report does not parse as guff.v1.ClientReport (protobuf wire format)");
  }
  // A client that closes its side after a good report still ends OK (and got frames).
  const RawStream normal = raw_bidi(server, "/guff.v1.Guff/Stream", {serialized(report(30))});
  EXPECT_TRUE(normal.status.ok()) << normal.status.error_message();
  EXPECT_EQ(server.stop(), 0);
}

// Issue 13 (5): the messages quote the limits the server applies (server_limits.h).
TEST(StatusCodes, EveryLimitsMessageStatesTheLimit) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  auto spawn_message = [&](auto edit) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    edit(req);
    guff::v1::SpawnReply reply;
    return stub->Spawn(context().get(), req, &reply).error_message();
  };
  EXPECT_EQ(spawn_message([](auto& r) { r.mutable_position()->set_y(2e7f); }),
            "position must be finite with |x|, |y|, |z| <= 1e7");
  EXPECT_EQ(spawn_message([](auto& r) { r.set_heading(1001.0f); }),
            "heading must be a finite angle in radians with |heading| <= 1000");
  EXPECT_EQ(spawn_message([](auto& r) { r.set_state(std::string(129, 's')); }), "state must be at most 128 characters");
  EXPECT_EQ(spawn_message([](auto& r) { r.set_type(""); }), "type must be 1..128 characters");
  auto command_message = [&](auto edit) {
    guff::v1::CommandRequest req;
    edit(req);
    guff::v1::CommandReply reply;
    return stub->Command(context().get(), req, &reply).error_message();
  };
  EXPECT_EQ(command_message([](auto& r) { r.mutable_damage()->set_hits(1001); }), "hits must be in 1..1000");
  EXPECT_EQ(command_message([](auto& r) { r.mutable_fire()->mutable_origin()->set_x(-2e7f); }),
            "origin and direction must be finite with |x|, |y|, |z| <= 1e7");
  EXPECT_EQ(command_message([](auto& r) { r.mutable_event()->set_event(std::string(200, 'e')); }),
            "event name must be 1..128 characters");
  auto stream_message = [&](const guff::v1::ClientReport& rep) {
    auto ctx = context(5);
    auto stream = stub->Stream(ctx.get());
    stream->Write(rep);
    guff::v1::Frame f;
    while (stream->Read(&f)) {
    }
    return stream->Finish().error_message();
  };
  auto radius = report(30);
  radius.mutable_interest()->mutable_radius()->set_radius(2e7f);
  EXPECT_EQ(stream_message(radius), "interest.radius.radius must be in (0, 1e7]");
  radius.mutable_interest()->mutable_radius()->set_radius(0.0f);
  EXPECT_EQ(stream_message(radius), "interest.radius.radius must be in (0, 1e7]");
  EXPECT_EQ(stream_message(report(2000)), "fps must be a finite number in (0, 1000], got 2000.000000");
  EXPECT_EQ(server.stop(), 0);
}

// Issue 13 (5): ServerStats.characters read 0 until the first tick after a snapshot was loaded.
TEST(StatusCodes, StatsCountTheSnapshotsCharactersBeforeTheFirstTick) {
  const std::string dir = temp_dir("status-stats");
  const std::string snap = dir + "/world.snap";
  constexpr int kCharacters = 25;
  uint64_t saved_tick = 0;
  {
    Guffd writer({"--snapshot-out", snap});
    ASSERT_GT(writer.port(), 0);
    auto stub = writer.stub();
    for (int i = 0; i < kCharacters; ++i) {
      guff::v1::SpawnRequest req;
      req.set_type("soldier");
      req.mutable_position()->set_x(static_cast<float>(i) * 100.0f);
      guff::v1::SpawnReply reply;
      ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok());
    }
    guff::v1::Snapshot s;
    ASSERT_TRUE(stub->GetSnapshot(context().get(), {}, &s).ok());
    saved_tick = s.tick();
    ASSERT_EQ(writer.stop(), 0);
  }
  // One tick a second: the first comes a second after start, after the call below.
  Guffd server({"--snapshot-in", snap, "--tick-rate", "1"});
  ASSERT_GT(server.port(), 0);
  guff::v1::ServerInfo info;
  ASSERT_TRUE(server.stub()->GetServerInfo(context().get(), {}, &info).ok());
  EXPECT_EQ(info.stats().characters(), static_cast<uint32_t>(kCharacters));
  EXPECT_GE(info.stats().tick(), saved_tick);
  EXPECT_EQ(server.stop(), 0);
}

// ServerReflectionRequest {string list_services = 7} asking for the list ("" : any).
const std::string kListServices("\x3a\x00", 2);

TEST(StatusCodes, ReflectionOnlyOnAnOpenServerAndHealthWithoutAToken) {
  {
    Guffd open_server({});
    ASSERT_GT(open_server.port(), 0);
    const RawStream r =
        raw_bidi(open_server, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", {kListServices});
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    ASSERT_EQ(r.replies.size(), 1u);
    EXPECT_NE(r.replies[0].find("guff.v1.Guff"), std::string::npos);
    EXPECT_EQ(open_server.stop(), 0);
  }
  const std::string dir = temp_dir("status-reflection");
  std::ofstream(dir + "/tokens") << "reflection-token-0123456789\n";
  Guffd server({"--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  for (const std::string token : {"", "reflection-token-0123456789"}) {
    const RawStream r =
        raw_bidi(server, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", {kListServices}, token);
    EXPECT_EQ(r.status.error_code(), StatusCode::UNIMPLEMENTED) << "token '" << token << "'";
    EXPECT_TRUE(r.replies.empty());
  }
  // Health: probes carry no token. HealthCheckRequest {} -> HealthCheckResponse {status: SERVING}.
  EXPECT_TRUE(raw_unary(server, "/grpc.health.v1.Health/Check", "").ok());
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
