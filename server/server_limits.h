#pragma once
// guffd's documented limits, in one place (not "limits.h": this folder is on the include path and
// would hide the C library's <limits.h>). The request checks (rpc_validation.h), the server's
// own option check (GuffServer::start) and guffd's settings (guffd_config) all read these, so a
// range is written once and every message quotes the same numbers (docs/network.md "Security and
// validation" lists the request limits).

#include <cstddef>
#include <cstdint>

namespace guff::server::limits {

// ---- request values -------------------------------------------------------------------------
inline constexpr size_t kMaxNameLength = 128;      // type, state and event names
inline constexpr size_t kMaxInterestIds = 4096;    // ids in one stream's interest list
inline constexpr double kMaxReportedFps = 1000.0;  // a ClientReport's fps is in (0, this]
inline constexpr float kMaxCoordinate = 1e7f;      // |x|, |y|, |z| of positions, directions, radii
inline constexpr float kMaxHeading = 1000.0f;      // |heading| in radians
inline constexpr uint32_t kMaxHits = 1000;         // one Damage command's hits
inline constexpr size_t kMaxEntities = 1024;       // entities in the world (AddEntity)

// ---- transport ------------------------------------------------------------------------------
inline constexpr int kMaxRequestBytes = 1024 * 1024;  // requests are small; a huge one is hostile
// Beyond gRPC's default 4 MiB: a frame of many skinned characters is large (docs/network.md).
inline constexpr int kMaxMessageBytes = 64 * 1024 * 1024;
inline constexpr size_t kTransportMemoryBytes = 512u * 1024u * 1024u;  // gRPC's resource quota

// ---- streams (the publisher; docs/network.md "Limits") ----------------------------------------
// A frame is never larger than the transport takes: a stream whose frame would be is refused
// (RESOURCE_EXHAUSTED, with what to change) before it is built. 1 KiB below the message limit
// leaves room for gRPC's framing.
inline constexpr int kMaxFrameBytes = kMaxMessageBytes - 1024;
// Characters one stream may watch in POSE_VERTICES_F32 / _Q16 (a skinned soldier is ~30 KB in
// f32): more is refused, so skinned vertices are for a few close characters, joints for crowds.
inline constexpr size_t kMaxVertexCharacters = 256;
// The fair share: the estimated bytes of all frames of one tick. When the due frames need more,
// the streams that ask for the most skip frames (deficit round robin) and the rest are served.
inline constexpr size_t kFanOutBytesPerTick = 8u * 1024u * 1024u;
// Delta formats: per stream, the codes of its last kDeltaHistoryFrames frames are kept (a
// baseline the client acknowledges must be one of them: at 30 fps, acknowledgements up to ~530 ms
// late still find theirs), of at most kMaxDeltaHistoryJoints joints per frame (16 bytes each:
// at most 2 MiB per stream). A frame's characters beyond that are sent as keys.
inline constexpr size_t kDeltaHistoryFrames = 16;
inline constexpr size_t kMaxDeltaHistoryJoints = 8192;
// POSE_STATE streams keep the states of their last kDeltaHistoryFrames frames likewise, at most
// this many characters per frame (an animation state is about 500 bytes; a raw frozen pose, rare,
// adds 28 bytes per joint); the others are sent as absolute records.
inline constexpr size_t kMaxStateHistoryCharacters = 1024;
// Bandwidth budgets (ClientReport.max_kbps, docs/network.md "Bandwidth budget"): the range a
// budget may take (kbit/s), the framing each frame is counted with (gRPC's 5-byte message prefix
// and an HTTP/2 DATA frame's 9-byte header), and the priorities' constants: a character at
// distance d from the eye weighs 1 / (1 + (d / kBudgetNearDistance)^2) (world units; as its size
// on screen), times kBudgetOutOfViewWeight when it is outside the client's view cone.
inline constexpr uint32_t kMinBudgetKbps = 16;
inline constexpr uint32_t kMaxBudgetKbps = 1000000;
inline constexpr size_t kFramingBytes = 14;
inline constexpr float kBudgetNearDistance = 256.0f;
inline constexpr float kBudgetOutOfViewWeight = 0.25f;
// GetSnapshot with include_binary, per client (token; all anonymous callers are one client): a
// token bucket of this burst refilled at this rate; beyond it RESOURCE_EXHAUSTED.
inline constexpr double kBinarySnapshotBurst = 2.0;
inline constexpr double kBinarySnapshotsPerSecond = 1.0;
// Binary snapshots being encoded or sent at once, GetSnapshot's and DownloadSnapshot's together,
// and at most one per client (snapshot_download.h): each holds a copy of the world and its
// encoding (about 6.7 KB per sample soldier). Beyond: RESOURCE_EXHAUSTED.
inline constexpr size_t kMaxSnapshotDownloads = 2;
// DownloadSnapshotRequest.chunk_bytes: 0 means the default; otherwise within the range.
inline constexpr uint32_t kDefaultSnapshotChunkBytes = 1u << 20;
inline constexpr uint32_t kMinSnapshotChunkBytes = 4096;
inline constexpr uint32_t kMaxSnapshotChunkBytes = 2u << 20;

// ---- options (ServerOptions; guffd's --flags and config keys) -------------------------------
// Inclusive [min, max]. guffd_config reports the flag/key; GuffServer::start the flag name.
struct Range {
  double min;
  double max;
  constexpr bool contains(double v) const { return v >= min && v <= max; }  // false for NaN
};
inline constexpr Range kTickRate{1.0, 1000.0};         // tick_rate, --tick-rate (Hz)
inline constexpr Range kMaxFps{1.0, kMaxReportedFps};  // max_fps, --max-fps
inline constexpr Range kMaxStreams{1.0, 100000.0};     // max_streams, --max-streams
inline constexpr Range kThreads{1.0, 64.0};            // world_threads, --threads
inline constexpr Range kDemoSoldiers{0.0, 10000.0};    // demo_soldiers, --demo-soldiers
inline constexpr Range kSnapshotEvery{0.0, 86400.0};   // snapshot_every, --snapshot-every (s; 0: off)
// snapshot_download_seconds, --snapshot-download-seconds: a binary snapshot call (GetSnapshot with
// include_binary, DownloadSnapshot) still running after this is cancelled, freeing its slot.
inline constexpr Range kSnapshotDownloadSeconds{1.0, 3600.0};
// max_characters, --max-characters: live characters (Spawn beyond: RESOURCE_EXHAUSTED); at most
// what a World can hold (world::kMaxCharacters, 2^20 - 1).
inline constexpr Range kMaxCharacters{1.0, 1048575.0};
// tick_budget_share, --tick-budget-share: the share of the tick (1 / tick rate) the world's own
// update may take by the measured estimate before Spawn is refused (0: no such check).
inline constexpr Range kTickBudgetShare{0.0, 1.0};

}  // namespace guff::server::limits
