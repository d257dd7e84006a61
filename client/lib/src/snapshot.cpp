#include "guff/client/snapshot.h"

#include <cmath>

#include "guff/base/atomic_file.h"
#include "guff/base/crc32c.h"

namespace guff::client {
namespace {

Error fail(const std::string& what) { return Error{"", 0, 0, "DownloadSnapshot: " + what}; }

}  // namespace

Result<DownloadedSnapshot> download_snapshot(const Connection& connection, const DownloadOptions& options) {
  if (!(options.timeout > 0.0 && options.timeout <= 3600.0))
    return fail("timeout must be in (0, 3600] seconds, got " + std::to_string(options.timeout));
  guff::v1::DownloadSnapshotRequest req;
  req.set_chunk_bytes(options.chunk_bytes);
  const auto ctx = connection.context(options.timeout);
  auto reader = connection.stub().DownloadSnapshot(ctx.get(), req);
  DownloadedSnapshot out;
  guff::v1::SnapshotChunk chunk;
  uint64_t total = 0;
  std::string problem;
  while (problem.empty() && reader->Read(&chunk)) {
    if (out.chunks == 0) {
      total = chunk.total_bytes();
      out.tick = chunk.tick();
      out.time = chunk.time();
      out.crc32c = chunk.crc32c();
      if (chunk.offset() != 0) problem = "the first chunk starts at " + std::to_string(chunk.offset()) + ", not 0";
      else if (total > (uint64_t{1} << 40))
        problem = "the header's total of " + std::to_string(total) + " bytes is absurd";
      else out.bytes.reserve(total);
    } else if (chunk.total_bytes() != 0 || chunk.crc32c() != 0) {
      problem = "chunk " + std::to_string(out.chunks) + " repeats the header";
    }
    if (problem.empty() && chunk.offset() != out.bytes.size())
      problem = "chunk " + std::to_string(out.chunks) + " starts at " + std::to_string(chunk.offset()) + ", expected " +
                std::to_string(out.bytes.size());
    if (problem.empty() && options.chunk_bytes != 0 && chunk.data().size() > options.chunk_bytes)
      problem = "chunk " + std::to_string(out.chunks) + " holds " + std::to_string(chunk.data().size()) +
                " bytes, more than the " + std::to_string(options.chunk_bytes) + " asked for";
    if (problem.empty() && out.bytes.size() + chunk.data().size() > total)
      problem = "the chunks hold more than the header's " + std::to_string(total) + " bytes";
    if (!problem.empty()) break;
    out.bytes.insert(out.bytes.end(), chunk.data().begin(), chunk.data().end());
    ++out.chunks;
    if (options.progress) options.progress(out.bytes.size(), total);
  }
  if (!problem.empty()) {
    ctx->TryCancel();
    reader->Finish();
    return fail(problem);
  }
  const grpc::Status s = reader->Finish();
  if (!s.ok()) return fail(status_text(s));
  if (out.chunks == 0) return fail("the server sent no chunk");
  if (out.bytes.size() != total)
    return fail("the stream ended after " + std::to_string(out.bytes.size()) + " of " + std::to_string(total) +
                " bytes");
  if (const uint32_t crc = crc32c(out.bytes); crc != out.crc32c) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "the bytes' CRC-32C is %08x, the header says %08x", crc, out.crc32c);
    return fail(buf);
  }
  return out;
}

Result<DownloadedSnapshot> download_snapshot_to(const Connection& connection, const std::string& path,
                                                const DownloadOptions& options) {
  Result<DownloadedSnapshot> got = download_snapshot(connection, options);
  if (!got.ok()) return got;
  if (auto written = write_file_atomic(path, got->bytes); !written.ok()) return written.error();
  return got;
}

}  // namespace guff::client
