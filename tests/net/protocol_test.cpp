// The protocol says what it does (the client-SDK issue, item 5), against the real guffd: unknown
// names are NOT_FOUND, ListTypes names the events, each Frame says the rate it is served at, a
// report without a format keeps the stream's, and health answers for the service by name.
#include <grpcpp/generic/generic_stub.h>

#include <future>

#include "net/net_support.h"

namespace guff::test {
namespace {

using Stream = grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>;

TEST(Protocol, SpawnInAnUnknownStateIsNotFoundAndNamesIt) {
  Guffd server({"--tick-rate", "60"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  req.set_state("flying");
  guff::v1::SpawnReply reply;
  const grpc::Status s = stub->Spawn(context().get(), req, &reply);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "no state 'flying' in character type 'soldier'");
  req.set_state("patrol");
  EXPECT_TRUE(stub->Spawn(context().get(), req, &reply).ok());
  EXPECT_EQ(server.stop(), 0);
}

TEST(Protocol, ListTypesNamesEachTypesEventsBuiltInFirst) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(server.stub()->ListTypes(context().get(), {}, &types).ok());
  ASSERT_EQ(types.types_size(), 1);
  const auto& events = types.types(0).events();
  const std::vector<std::string> builtin = {"done", "lost", "near", "safe", "detect", "shot", "death"};
  ASSERT_GE(events.size(), int(builtin.size()));
  for (size_t i = 0; i < builtin.size(); ++i) EXPECT_EQ(events[int(i)], builtin[i]) << i;
  // Every name listed is one Command.event accepts.
  auto stub = server.stub();
  guff::v1::SpawnRequest spawn;
  spawn.set_type("soldier");
  guff::v1::SpawnReply spawned;
  ASSERT_TRUE(stub->Spawn(context().get(), spawn, &spawned).ok());
  for (const std::string& e : events) {
    guff::v1::CommandRequest cmd;
    cmd.mutable_event()->set_id(spawned.id());
    cmd.mutable_event()->set_event(e);
    guff::v1::CommandReply reply;
    EXPECT_TRUE(stub->Command(context().get(), cmd, &reply).ok()) << e;
  }
  EXPECT_EQ(server.stop(), 0);
}

TEST(Protocol, FramesCarryTheirServedRateAndAFpsOnlyReportKeepsTheFormat) {
  Guffd server({"--demo", "--demo-soldiers", "2", "--tick-rate", "60", "--max-fps", "40"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  auto ctx = context(120);
  std::unique_ptr<Stream> stream = stub->Stream(ctx.get());
  // 500 fps asked, 40 served (--max-fps): the clamping is in every frame.
  ASSERT_TRUE(stream->Write(report(500, guff::v1::POSE_JOINTS_QUANTIZED)));
  guff::v1::Frame f;
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(stream->Read(&f));
    EXPECT_EQ(f.fps(), 40.0);
    ASSERT_GT(f.characters_size(), 0);
    EXPECT_EQ(f.characters(0).format(), guff::v1::POSE_JOINTS_QUANTIZED);
    EXPECT_FALSE(f.characters(0).pose().empty());
  }
  // A report that sets only fps: the rate changes, the format stays.
  guff::v1::ClientReport only_fps;
  only_fps.set_fps(20);
  ASSERT_FALSE(only_fps.has_format());
  ASSERT_TRUE(stream->Write(only_fps));
  bool changed = false;
  for (int i = 0; i < 200 && !changed; ++i) {
    ASSERT_TRUE(stream->Read(&f));
    changed = f.fps() == 20.0;
  }
  ASSERT_TRUE(changed) << "the new rate never showed";
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(stream->Read(&f));
    EXPECT_EQ(f.fps(), 20.0);
    ASSERT_GT(f.characters_size(), 0);
    EXPECT_EQ(f.characters(0).format(), guff::v1::POSE_JOINTS_QUANTIZED);
    EXPECT_FALSE(f.characters(0).pose().empty());
  }
  // An explicit POSE_NONE (now present on the wire) does switch to state only.
  ASSERT_TRUE(stream->Write(report(20, guff::v1::POSE_NONE)));
  bool none = false;
  for (int i = 0; i < 200 && !none; ++i) {
    ASSERT_TRUE(stream->Read(&f));
    none = f.characters_size() > 0 && f.characters(0).format() == guff::v1::POSE_NONE;
  }
  EXPECT_TRUE(none);
  ctx->TryCancel();
  EXPECT_EQ(server.stop(), 0);
}

// grpc.health.v1.Health/Check with a hand-encoded HealthCheckRequest {string service = 1}; the
// reply's status (HealthCheckResponse {ServingStatus status = 1}, SERVING = 1) or -1, and the
// call's status code.
std::pair<int, grpc::StatusCode> health(const Guffd& server, const std::string& service) {
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  std::string request;
  if (!service.empty()) {
    request.push_back('\x0a');
    request.push_back(static_cast<char>(service.size()));
    request += service;
  }
  grpc::Slice slice(request);
  grpc::ByteBuffer in(&slice, 1), out;
  auto ctx = context();
  std::promise<grpc::Status> done;
  stub.UnaryCall(ctx.get(), "/grpc.health.v1.Health/Check", grpc::StubOptions(), &in, &out,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  const grpc::Status s = done.get_future().get();
  if (!s.ok()) return {-1, s.error_code()};
  std::vector<grpc::Slice> slices;
  (void)out.Dump(&slices);
  std::string bytes;
  for (const grpc::Slice& x : slices) bytes.append(reinterpret_cast<const char*>(x.begin()), x.size());
  if (bytes.empty()) return {0, s.error_code()};  // status 0 (UNKNOWN) is not written
  if (bytes.size() != 2 || bytes[0] != '\x08') return {-2, s.error_code()};
  return {bytes[1], s.error_code()};
}

TEST(Protocol, HealthAnswersForTheServerAndForTheServiceByName) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(health(server, ""), std::make_pair(1, grpc::StatusCode::OK));
  EXPECT_EQ(health(server, "guff.v1.Guff"), std::make_pair(1, grpc::StatusCode::OK));
  EXPECT_EQ(health(server, "guff.v1.Nothing").second, grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
