// DownloadSnapshot end to end (issue 11): the world's binary snapshot of any size in chunks,
// against the real guffd on loopback, with the SDK's download_snapshot and the `guff snapshot -o`
// command. Asserted by what arrives and what the server answers, never by wall time: a download
// that must stay in progress is one whose reader has stopped reading a snapshot far larger than
// gRPC's flow-control window.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "guff/base/crc32c.h"
#include "guff/client/snapshot.h"
#include "guff/world/world.h"
#include "net/net_support.h"
#include "server_limits.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

using grpc::StatusCode;
using Reader = grpc::ClientReader<guff::v1::SnapshotChunk>;

// What a world holding `bytes` says about it: "" and its character count, or the load error.
std::string load(const std::vector<uint8_t>& bytes, size_t* characters = nullptr, uint64_t* tick = nullptr,
                 std::vector<uint8_t>* reencoded = nullptr) {
  world::World w;
  if (!w.add_type(soldier_type()).ok()) return "no soldier type";
  auto r = w.load_snapshot_bytes(bytes);
  if (!r.ok()) return r.error().to_string();
  if (characters) *characters = w.num_characters();
  if (tick) *tick = w.tick_count();
  if (reencoded) *reencoded = w.save_snapshot_bytes();
  return "";
}

client::Connection connection(const Guffd& server, const std::string& token = "") {
  client::ConnectOptions o;
  o.address = server.address();
  o.token = token;
  o.timeout = 120.0;
  return std::move(*client::Connection::open(o));
}

// A download started with `token`, read up to its first chunk, then left unread. Its channel does
// not probe the bandwidth-delay product: with the probe, gRPC's client grows its receive window
// and took the whole 6.7 MB without being read (seen once in 20 runs); without it the window stays
// at 64 KiB and moves only as the test reads, so the server's writes stop.
struct Stalled {
  std::unique_ptr<guff::v1::Guff::Stub> stub;
  std::unique_ptr<grpc::ClientContext> ctx;
  std::unique_ptr<Reader> reader;
  guff::v1::SnapshotChunk first;
  bool started = false;
};
Stalled stall(const Guffd& server, const std::string& token, uint32_t chunk_bytes = 4096) {
  Stalled s;
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  s.stub =
      guff::v1::Guff::NewStub(grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  s.ctx = context(300, token);
  guff::v1::DownloadSnapshotRequest req;
  req.set_chunk_bytes(chunk_bytes);
  s.reader = s.stub->DownloadSnapshot(s.ctx.get(), req);
  s.started = s.reader->Read(&s.first);
  return s;
}

grpc::Status download_status(const Guffd& server, const std::string& token, std::vector<uint8_t>* bytes = nullptr) {
  auto stub = server.stub();
  auto ctx = context(120, token);
  auto reader = stub->DownloadSnapshot(ctx.get(), {});
  guff::v1::SnapshotChunk c;
  std::vector<uint8_t> got;
  while (reader->Read(&c)) got.insert(got.end(), c.data().begin(), c.data().end());
  if (bytes) *bytes = std::move(got);
  return reader->Finish();
}

std::string token_file(const std::string& dir, const std::vector<std::string>& tokens) {
  std::ofstream out(dir + "/tokens");
  for (const std::string& t : tokens) out << t << "\n";
  return dir + "/tokens";
}

const std::string kAlice = "download-alice-0123456789", kBob = "download-bob-0123456789",
                  kCarol = "download-carol-0123456789";

TEST(SnapshotDownload, ChunksAreContiguousWithOneHeaderAndTheBytesAreTheWorldsCanonicalSnapshot) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  auto ctx = context(60);
  guff::v1::DownloadSnapshotRequest req;
  req.set_chunk_bytes(4096);
  auto reader = stub->DownloadSnapshot(ctx.get(), req);
  std::vector<guff::v1::SnapshotChunk> chunks;
  guff::v1::SnapshotChunk c;
  while (reader->Read(&c)) chunks.push_back(c);
  const grpc::Status s = reader->Finish();
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_GE(chunks.size(), 3u);
  const uint64_t total = chunks[0].total_bytes();
  std::vector<uint8_t> bytes;
  for (size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].offset(), bytes.size()) << "chunk " << i;
    if (i + 1 < chunks.size()) {
      EXPECT_EQ(chunks[i].data().size(), 4096u) << "chunk " << i;
    }
    EXPECT_LE(chunks[i].data().size(), 4096u);
    EXPECT_GT(chunks[i].data().size(), 0u);
    if (i > 0) {  // the header only in the first
      EXPECT_EQ(chunks[i].total_bytes(), 0u);
      EXPECT_EQ(chunks[i].crc32c(), 0u);
      EXPECT_EQ(chunks[i].tick(), 0u);
    }
    bytes.insert(bytes.end(), chunks[i].data().begin(), chunks[i].data().end());
  }
  EXPECT_EQ(bytes.size(), total);
  EXPECT_EQ(crc32c(bytes), chunks[0].crc32c());
  EXPECT_EQ(chunks.size(), (total + 4095) / 4096);
  size_t characters = 0;
  uint64_t tick = 0;
  std::vector<uint8_t> again;
  ASSERT_EQ(load(bytes, &characters, &tick, &again), "");
  EXPECT_EQ(characters, 12u);
  EXPECT_EQ(tick, chunks[0].tick());
  EXPECT_EQ(again, bytes) << "the download is not the world's canonical encoding";

  // The SDK, the server's default chunk size (1 MiB: this world's 80 KB in one chunk).
  auto got = client::download_snapshot(connection(server));
  ASSERT_TRUE(got.ok()) << got.error().to_string();
  EXPECT_EQ(got->chunks, 1);
  EXPECT_GE(got->tick, tick);
  EXPECT_EQ(load(got->bytes), "");
  EXPECT_EQ(server.stop(), 0);
}

TEST(SnapshotDownload, AWorldOverTheReplyLimitIsDownloadedWhereGetSnapshotIsRefused) {
  // 10,600 sample soldiers: about 70.6 MB of snapshot (6,663 bytes each), over the 64 MiB unary
  // reply. The demo makes 10,000 (its most); Spawn adds the rest.
  Guffd server(
      {"--demo", "--demo-soldiers", "10000", "--tick-rate", "5", "--threads", "2", "--tick-budget-share", "0"});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  for (int i = 0; i < 600; ++i) {
    guff::v1::SpawnRequest spawn;
    spawn.set_type("soldier");
    spawn.mutable_position()->set_x(static_cast<float>(i));
    guff::v1::SpawnReply reply;
    ASSERT_TRUE(stub->Spawn(context(60).get(), spawn, &reply).ok()) << i;
  }
  // A client that takes replies of any size, so that the refusal is the server's.
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  auto big =
      guff::v1::Guff::NewStub(grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  guff::v1::GetSnapshotRequest req;
  req.set_include_binary(true);
  guff::v1::Snapshot snap;
  const grpc::Status unary = big->GetSnapshot(context(120).get(), req, &snap);
  EXPECT_EQ(unary.error_code(), StatusCode::RESOURCE_EXHAUSTED) << unary.error_message();
  EXPECT_NE(unary.error_message().find("over the reply limit of 67108864 bytes"), std::string::npos)
      << unary.error_message();
  EXPECT_NE(unary.error_message().find("DownloadSnapshot (guff snapshot -o FILE)"), std::string::npos);
  EXPECT_TRUE(snap.binary().empty());
  EXPECT_EQ(snap.characters_size(), 0);

  const std::string dir = temp_dir("download-large");
  const std::string path = dir + "/world.snap";
  uint64_t last_total = 0;
  int progress_calls = 0;
  client::DownloadOptions o;
  o.progress = [&](uint64_t received, uint64_t total) {
    EXPECT_GT(received, 0u);
    EXPECT_LE(received, total);
    last_total = total;
    ++progress_calls;
  };
  auto got = client::download_snapshot_to(connection(server), path, o);
  ASSERT_TRUE(got.ok()) << got.error().to_string();
  EXPECT_GT(got->bytes.size(), static_cast<size_t>(server::limits::kMaxMessageBytes));
  EXPECT_EQ(static_cast<uint64_t>(progress_calls), static_cast<uint64_t>(got->chunks));
  EXPECT_EQ(last_total, got->bytes.size());
  EXPECT_EQ(got->chunks, static_cast<int>((got->bytes.size() + (1u << 20) - 1) >> 20));
  size_t characters = 0;
  ASSERT_EQ(load(got->bytes, &characters), "");
  EXPECT_EQ(characters, 10600u);
  EXPECT_EQ(std::filesystem::file_size(path), got->bytes.size());
  EXPECT_EQ(server.stop(), 0);

  // guffd loads the file: the same 10,600 characters.
  Guffd loaded({"--snapshot-in", path, "--tick-rate", "5", "--threads", "2"});
  ASSERT_GT(loaded.port(), 0);
  guff::v1::Snapshot summary;
  ASSERT_TRUE(loaded.stub()->GetSnapshot(context(120).get(), {}, &summary).ok());
  EXPECT_EQ(summary.characters_size(), 10600);
  EXPECT_GE(summary.tick(), got->tick);
  EXPECT_EQ(loaded.stop(), 0);
}

TEST(SnapshotDownload, OneAtATimePerClientAndTwoInAllOthersKeepTheirFrames) {
  const std::string dir = temp_dir("download-limits");
  // 1,000 soldiers: about 6.7 MB, far more than a stalled reader's flow-control window.
  Guffd server({"--demo", "--demo-soldiers", "1000", "--tick-rate", "10", "--token-file",
                token_file(dir, {kAlice, kBob, kCarol})});
  ASSERT_GT(server.port(), 0);
  Stalled alice = stall(server, kAlice);
  ASSERT_TRUE(alice.started);
  EXPECT_EQ(alice.first.offset(), 0u);
  EXPECT_GT(alice.first.total_bytes(), 4u << 20);

  // Alice again: one at a time per client.
  grpc::Status s = download_status(server, kAlice);
  EXPECT_EQ(s.error_code(), StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_NE(s.error_message().find("one binary snapshot at a time per client"), std::string::npos) << s.error_message();

  // Bob takes the second slot; Carol finds both taken, for both calls.
  Stalled bob = stall(server, kBob);
  ASSERT_TRUE(bob.started);
  s = download_status(server, kCarol);
  EXPECT_EQ(s.error_code(), StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_NE(s.error_message().find(std::to_string(server::limits::kMaxSnapshotDownloads) +
                                   " binary snapshots are being sent"),
            std::string::npos)
      << s.error_message();
  auto stub = server.stub();
  guff::v1::GetSnapshotRequest binary;
  binary.set_include_binary(true);
  guff::v1::Snapshot snap;
  s = stub->GetSnapshot(context(30, kCarol).get(), binary, &snap);
  EXPECT_EQ(s.error_code(), StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_TRUE(snap.binary().empty());

  // Meanwhile everything else is served: summaries, and a stream a frame on every tick.
  ASSERT_TRUE(stub->GetSnapshot(context(30, kCarol).get(), {}, &snap).ok());
  EXPECT_EQ(snap.characters_size(), 1000);
  {
    auto ctx = context(60, kCarol);
    auto stream = stub->Stream(ctx.get());
    guff::v1::ClientReport r = report(10, guff::v1::POSE_JOINTS_QUANTIZED);
    for (int i = 0; i < 20; ++i) r.mutable_interest()->mutable_ids()->add_ids(snap.characters(i).id());
    ASSERT_TRUE(stream->Write(r));
    std::vector<FrameMark> marks;
    guff::v1::Frame f;
    while (marks.size() < 60 && stream->Read(&f)) marks.push_back({f.tick(), f.drops()});
    ctx->TryCancel();
    ASSERT_EQ(marks.size(), 60u);
    uint64_t lost = 0;
    EXPECT_TRUE(on_frame_grid(marks, 1, &lost));
    // A frame on every tick but what this test's own reader lost (at most 10% on a loaded machine).
    EXPECT_LE(lost * 10, marks.back().tick - marks.front().tick);
  }

  // Alice reads hers to the end: complete and loadable; then her slot is free for Carol (the
  // server releases it as the call ends, just after Alice sees the status).
  std::vector<uint8_t> bytes(alice.first.data().begin(), alice.first.data().end());
  guff::v1::SnapshotChunk c;
  while (alice.reader->Read(&c)) bytes.insert(bytes.end(), c.data().begin(), c.data().end());
  s = alice.reader->Finish();
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(bytes.size(), alice.first.total_bytes());
  EXPECT_EQ(crc32c(bytes), alice.first.crc32c());
  EXPECT_EQ(load(bytes), "");
  std::vector<uint8_t> carols;
  ASSERT_TRUE(wait_until([&] { return download_status(server, kCarol, &carols).ok(); }));
  EXPECT_EQ(load(carols), "");
  bob.ctx->TryCancel();
  EXPECT_EQ(bob.reader->Finish().error_code(), StatusCode::CANCELLED);
  EXPECT_EQ(server.stop(), 0);
}

TEST(SnapshotDownload, AReaderThatStopsIsCancelledAfterTheLimitAndItsSlotFreed) {
  Guffd server({"--demo", "--demo-soldiers", "1000", "--tick-rate", "10", "--snapshot-download-seconds", "1"});
  ASSERT_GT(server.port(), 0);
  Stalled stalled = stall(server, "");
  ASSERT_TRUE(stalled.started);
  const uint64_t total = stalled.first.total_bytes();
  // While the stalled download holds the slot, the same client is refused; once the watchdog
  // cancels it, the slot is free and a download of the same client completes.
  std::vector<uint8_t> bytes;
  int refused = 0;
  ASSERT_TRUE(wait_until([&] {
    const grpc::Status s = download_status(server, "", &bytes);
    if (s.error_code() == StatusCode::RESOURCE_EXHAUSTED &&
        s.error_message().find("one binary snapshot at a time per client") != std::string::npos)
      ++refused;
    return s.ok();
  }));
  EXPECT_GT(bytes.size(), 0u);
  EXPECT_EQ(load(bytes), "");
  // The stalled reader finds its stream cut: what was buffered, then CANCELLED, short of the total.
  uint64_t received = stalled.first.data().size();
  guff::v1::SnapshotChunk c;
  while (stalled.reader->Read(&c)) received += c.data().size();
  const grpc::Status s = stalled.reader->Finish();
  EXPECT_EQ(s.error_code(), StatusCode::CANCELLED) << s.error_message();
  EXPECT_LT(received, total);
  EXPECT_EQ(server.stop(), 0);
}

TEST(SnapshotDownload, BadRequestsGetTheirStatusAndTheServerServesOn) {
  const std::string dir = temp_dir("download-bad");
  Guffd server({"--demo", "--token-file", token_file(dir, {kAlice})});
  ASSERT_GT(server.port(), 0);
  for (uint32_t bad : {1u, 4095u, (2u << 20) + 1}) {
    auto stub = server.stub();
    auto ctx = context(30, kAlice);
    guff::v1::DownloadSnapshotRequest req;
    req.set_chunk_bytes(bad);
    auto reader = stub->DownloadSnapshot(ctx.get(), req);
    guff::v1::SnapshotChunk c;
    EXPECT_FALSE(reader->Read(&c));
    const grpc::Status s = reader->Finish();
    EXPECT_EQ(s.error_code(), StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_EQ(s.error_message(),
              "chunk_bytes must be 0 (the default, 1048576) or in [4096, 2097152], got " + std::to_string(bad));
  }
  // No token, a wrong one.
  for (const std::string& token : {std::string(), std::string("not-a-token-0123456789")}) {
    const grpc::Status s = download_status(server, token);
    EXPECT_EQ(s.error_code(), StatusCode::UNAUTHENTICATED) << token;
  }
  // The extremes of the range are served.
  for (uint32_t good : {4096u, 2u << 20}) {
    client::DownloadOptions o;
    o.chunk_bytes = good;
    auto got = client::download_snapshot(connection(server, kAlice), o);
    ASSERT_TRUE(got.ok()) << got.error().to_string();
    EXPECT_EQ(load(got->bytes), "");
  }
  // The SDK says what the server said.
  client::DownloadOptions tiny;
  tiny.chunk_bytes = 10;
  auto refused = client::download_snapshot(connection(server, kAlice), tiny);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().message,
            "DownloadSnapshot: INVALID_ARGUMENT (3): chunk_bytes must be 0 (the default, 1048576) or in [4096, "
            "2097152], got 10");
  EXPECT_EQ(server.stop(), 0);
}

// guff snapshot -o FILE: the file loads; a refused download leaves an existing file as it was.
TEST(SnapshotDownload, TheCliWritesTheFileCrashSafeAndKeepsTheOldOneOnFailure) {
  Guffd server({"--demo"});
  ASSERT_GT(server.port(), 0);
  const std::string dir = temp_dir("download-cli");
  const std::string path = dir + "/world.snap";
  const std::string guff = bin_path("guff") + " snapshot --server " + server.address();
  std::string out, err;
  ASSERT_EQ(run_command(guff + " -o " + path + " --chunk-bytes 8192", &out, &err), 0) << err;
  EXPECT_NE(out.find("snapshot of tick "), std::string::npos) << out;
  EXPECT_NE(out.find(" chunks, CRC-32C "), std::string::npos) << out;
  EXPECT_NE(out.find("written to " + path), std::string::npos) << out;
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(load(bytes), "");
  ASSERT_EQ(run_command(guff + " -o " + path + " --json", &out, &err), 0) << err;
  EXPECT_NE(out.find("\"chunks\": 1, \"crc32c\": \""), std::string::npos) << out;
  EXPECT_EQ(err, "");  // no progress line when stderr is not a terminal

  std::ofstream(dir + "/keep.snap") << "an older file";
  EXPECT_EQ(run_command(guff + " -o " + dir + "/keep.snap --chunk-bytes 100", &out, &err), 1);
  EXPECT_NE(err.find("INVALID_ARGUMENT (3): chunk_bytes must be 0"), std::string::npos) << err;
  std::ifstream kept(dir + "/keep.snap");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(kept)), std::istreambuf_iterator<char>()), "an older file");
  EXPECT_EQ(run_command(guff + " -o " + path + " --chunk-bytes 3000000", &out, &err), 1);
  EXPECT_NE(err.find("--chunk-bytes"), std::string::npos) << err;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
