#pragma once
// guff::client — the world's binary snapshot (guff.snapshot.v1, docs/processing.md "Snapshot
// format") from a guffd, whatever its size: DownloadSnapshot streams it in chunks
// (docs/network.md "Snapshot downloads"); GetSnapshot's include_binary carries it only while the
// whole reply fits one 64 MiB message (about 9,900 sample soldiers).
//
// The download is checked as it arrives: every chunk must start where the previous one ended and
// hold at most the chunk size asked for, the first must carry the header, and the bytes must add
// up to the header's total and CRC-32C. The result is what World::load_snapshot_bytes() and
// `guffd --snapshot-in` take. Blocking; thread-safe as the Connection is.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "guff/base/result.h"
#include "guff/client/connection.h"

namespace guff::client {

struct DownloadOptions {
  uint32_t chunk_bytes = 0;  // 0: the server's default (1 MiB); else 4 KiB .. 2 MiB
  double timeout = 600.0;    // seconds for the whole download, (0, 3600]
  // Called after each chunk with the bytes received so far and the total (on the calling thread).
  std::function<void(uint64_t received, uint64_t total)> progress;
};

struct DownloadedSnapshot {
  std::vector<uint8_t> bytes;
  uint64_t tick = 0;    // the world tick it was taken after
  double time = 0.0;    // world time then, seconds
  uint32_t crc32c = 0;  // of `bytes`, as the server sent it and as checked
  int chunks = 0;
};

// Downloads the snapshot; an Error says what went wrong: the status ("RESOURCE_EXHAUSTED (8): at
// most 1 per second per client ...") or what in the stream was not as promised.
Result<DownloadedSnapshot> download_snapshot(const Connection& connection, const DownloadOptions& options = {});

// Downloads it and writes it to `path` crash-safe (a temporary file, fsync, rename:
// guff/base/atomic_file.h); on any failure the file at `path` is left as it was.
Result<DownloadedSnapshot> download_snapshot_to(const Connection& connection, const std::string& path,
                                                const DownloadOptions& options = {});

}  // namespace guff::client
