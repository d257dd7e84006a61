#pragma once
// guff::client::Subscription — one Stream of frames from a guffd, kept open: frames arrive on a
// thread the subscription owns (the "library thread"), either by a callback or into a bounded
// queue the application polls; fps, interest and format change live from any thread; a stream that
// ends for a reason worth retrying is reopened with backoff and re-subscribed with the full current
// settings; statistics are a thread-safe snapshot.
//
// Why the gRPC sync API on a thread of our own (and not the callback API's ClientBidiReactor): the
// subscription needs a thread anyway (backoff waits, and a frame callback that may block without
// holding up gRPC's shared callback threads); a blocking Read into one reused Frame on that thread
// is the simplest allocation-light loop; a callback that blocks simply stops reading, and the
// server's flow control then drops frames for this stream (counted in Frame.drops) exactly as for
// any slow reader. Live changes are sync Writes from the caller's thread: gRPC allows one Write
// concurrently with the Read, and a mutex keeps the Writes one at a time.
//
// Reconnecting (SubscribeOptions::reconnect, on by default). A stream that ends with one of
//   UNAVAILABLE (nobody listening, the server went away, "guffd is shutting down"), OK or CANCELLED
//   without a stop() (the server or a proxy ended the stream), DEADLINE_EXCEEDED, INTERNAL, UNKNOWN,
//   ABORTED (transport failures and proxies)
// is retried: after a delay of backoff.initial * multiplier^n seconds (n: the attempts in a row that
// delivered no frame; at most backoff.max), scaled by a random factor in [1 - jitter, 1 + jitter],
// a new stream is opened on a fresh channel (so gRPC's own channel backoff does not add to ours) and
// sent one report with every current setting. Every other status — UNAUTHENTICATED,
// PERMISSION_DENIED, INVALID_ARGUMENT, RESOURCE_EXHAUSTED (too many streams or ids, a frame over
// the receive limit), NOT_FOUND, FAILED_PRECONDITION, UNIMPLEMENTED, ... — would fail again: the
// subscription stops and reports it (state() kStopped, last_status()).
//
// Threads: every public member may be called from any thread, the callbacks included, except that
// the destructor must not run on the library thread (a callback may call stop(); it then does not
// wait for the thread, which ends once the callback returns). The callbacks run on the library
// thread, one at a time, and must not throw.
//
// Allocation: after warm-up (frames of a steady size) the per-frame path of our code — the
// statistics, the queue (a ring of Frames swapped, never copied), poll()/wait_for() swapping into
// the caller's Frame, the callback's call — allocates nothing; the application's side of poll mode
// allocates nothing at all. gRPC's Read does allocate by itself (measured on the reading thread
// with gRPC 1.51 and protobuf 3.21, a 12-character frame: ~15.6 mallocs per Read — one per
// character in the parse, whose generated Clear() deletes each CharacterFrame's `position`
// sub-message, ~2 operator news in grpc++ and ~1.5 C mallocs in gRPC core). The tests in
// tests/client/subscription_test.cpp measure both sides (operator new only outside ASan).

#include <grpcpp/grpcpp.h>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "guff/base/result.h"
#include "guff/client/connection.h"
#include "guff/v1/guff.pb.h"

namespace guff::client {

// The protocol's limits (docs/network.md), checked here so that a bad value is refused by the call
// that sets it instead of ending the stream with INVALID_ARGUMENT / RESOURCE_EXHAUSTED.
inline constexpr double kMaxStreamFps = 1000.0;  // a report's fps is in (0, this]
inline constexpr size_t kMaxInterestIds = 4096;  // ids in one interest list
inline constexpr size_t kLatencySamples = 1024;  // latency percentiles: over the last this many frames
inline constexpr size_t kRateSamples = 1024;     // fps and bytes/s: at most this many frames in the window

// Which characters a stream carries: all of them, a set of ids, or those within a sphere.
struct Interest {
  enum class Kind { kAll, kIds, kSphere };
  Kind kind = Kind::kAll;
  std::vector<uint32_t> ids;      // kIds (the server treats it as a set)
  std::array<float, 3> centre{};  // kSphere: world position, Z up
  float radius = 0.0f;            // kSphere: > 0

  static Interest all() { return {}; }
  static Interest only(std::vector<uint32_t> ids) { return {Kind::kIds, std::move(ids), {}, 0.0f}; }
  static Interest sphere(float x, float y, float z, float radius) { return {Kind::kSphere, {}, {x, y, z}, radius}; }
  bool operator==(const Interest&) const = default;
};

// Where the application looks from (ClientReport.view): a bandwidth budget sends characters nearer
// the eye, and inside the view cone, more often (docs/network.md "Bandwidth budget").
struct View {
  std::array<float, 3> eye{};      // world position, Z up
  std::array<float, 3> forward{};  // the view direction (any length; zero: no cone)
  float half_angle = 0.0f;         // radians in [0, pi]; 0: no cone (every character is in view)
  bool operator==(const View&) const = default;
};
inline constexpr uint32_t kMinBudgetKbps = 16;       // a budget is 0 (none) or in [this, kMaxBudgetKbps]
inline constexpr uint32_t kMaxBudgetKbps = 1000000;  // kbit/s

// The delay before each new attempt (see the header comment).
struct Backoff {
  double initial = 0.1;     // seconds, after a stream that had delivered frames
  double max = 5.0;         // seconds, the cap (before jitter)
  double multiplier = 2.0;  // >= 1: each further attempt without a frame multiplies the delay
  double jitter = 0.2;      // in [0, 1): each delay is scaled by a uniform random factor in [1 - jitter, 1 + jitter]
  // Attempts in a row that deliver no frame before the subscription gives up and stops with the
  // last one's status; 0: never gives up (while the statuses are retryable).
  size_t max_retries = 0;
};

enum class SubscriptionState {
  kConnecting,  // a stream is being opened, or is open and has delivered no frame yet
  kStreaming,   // the current stream has delivered frames
  kBackingOff,  // the last stream ended with a retryable status; waiting before the next attempt
  kStopped,     // ended: stop(), a status that is not retried, reconnect off, or max_retries reached
};
const char* state_name(SubscriptionState s);  // "connecting", "streaming", "backing_off", "stopped"

// What the subscription asks the server for. All three are sent in the first report of every stream.
struct StreamSettings {
  double fps = 30.0;                                  // (0, kMaxStreamFps]; the server clamps to its max_fps
  Interest interest;                                  // default: all
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;  // the protocol's default: state only
  // A bandwidth budget (kbit/s of frames, framing included; 0: none). When the interest does not
  // fit, frames leave characters out (Frame.deferred_id_gaps): keep their last state.
  uint32_t max_kbps = 0;
  std::optional<View> view;  // the budget's eye and view cone (none: the sphere's centre, if any)
};

struct SubscribeOptions {
  double fps = 30.0;
  Interest interest;
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;
  uint32_t max_kbps = 0;     // StreamSettings::max_kbps
  std::optional<View> view;  // StreamSettings::view
  size_t queue_frames = 8;   // poll mode (no frame callback): the queue's bound, >= 1; full: the oldest is dropped
  bool reconnect = true;     // false: the first stream's end stops the subscription, whatever its status
  // Delta formats: ask for compact headers (ClientReport.compact_header): each character's header
  // fields as a few bytes against a baseline. The library restores the full fields before a frame
  // is handed over, so frames look the same either way; only the bytes on the wire differ.
  bool compact_header = true;
  Backoff backoff;
  double stats_window = 1.0;  // seconds, (0, 60]: the window of Stats::fps and Stats::bytes_per_second
  // Called on the library thread each time a stream ends (not for the one stop() ended), with its
  // status and what happens next: kBackingOff (a retry follows) or kStopped. It runs before
  // state() reports `next`, so it has returned once wait_stopped() does.
  std::function<void(const grpc::Status& status, SubscriptionState next)> on_status;
};

// What came with a frame.
struct FrameMeta {
  int64_t received_steady_ns = 0;  // std::chrono::steady_clock when Read returned it
  int64_t received_unix_ns = 0;    // the system clock at the same moment (Frame.sampled_unix_ns is the server's)
  size_t wire_bytes = 0;           // Frame.ByteSizeLong(): the message's size on the wire, framing excluded
  // The characters' pose bytes as they arrived (POSE_JOINTS_QUANTIZED_DELTA records before the
  // subscription resolved them to keys: what the network carried).
  size_t wire_pose_bytes = 0;
  uint64_t session = 0;  // 1 for the first stream that delivered frames, +1 for each later one
};

// A snapshot of the subscription's counters. Counts are since start(), over every session.
struct Stats {
  uint64_t frames = 0;  // frames received (the ones the full queue dropped included)
  uint64_t bytes = 0;   // their wire_bytes
  // Rates over a sliding window of the receive times: the frames (bytes) received in the last
  // stats_window seconds before the call, over stats_window. Until a whole window has passed since
  // the first frame (or when more than kRateSamples frames fall in it), the frames' own rate: n - 1
  // intervals over the span from the oldest to the newest of them. window_seconds is the span used
  // (0: no rate yet, e.g. a single frame).
  double fps = 0.0;
  double bytes_per_second = 0.0;
  double window_seconds = 0.0;
  // Latency = received_unix_ns - Frame.sampled_unix_ns (meaningful when the clocks agree), in
  // milliseconds, nearest-rank percentiles over the last min(frames, kLatencySamples) frames.
  struct Latency {
    double p50_ms = 0.0, p90_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
    size_t samples = 0;
  } latency;
  uint64_t server_drops = 0;  // frames the server dropped for this subscription: Frame.drops, summed over sessions
  uint64_t local_drops = 0;   // poll mode: frames the full queue dropped
  uint64_t queued = 0;        // poll mode: frames waiting in the queue
  uint64_t attempts = 0;      // streams opened
  uint64_t reconnects = 0;    // sessions after the first (session - 1, or 0)
  uint64_t session = 0;       // the current (or last) session; 0 before the first frame
  double stream_fps = 0.0;    // the rate the stream is served at: the last frame's Frame.fps
  SubscriptionState state = SubscriptionState::kConnecting;
};

class Subscription {
 public:
  using FrameCallback = std::function<void(const guff::v1::Frame& frame, const FrameMeta& meta)>;

  // Checks the options (fps, interest, format, queue_frames, backoff, stats_window) and starts the
  // library thread, which opens the first stream. The subscription keeps a copy of `connection`
  // (its options) and opens channels of its own. With `on_frame`, each frame is passed to it on
  // the library thread (the Frame is reused after the call returns: copy what must outlive it);
  // without, frames go to the queue for poll()/wait_for().
  static Result<std::unique_ptr<Subscription>> start(const Connection& connection, SubscribeOptions options,
                                                     FrameCallback on_frame = {});
  ~Subscription();  // stop()
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  // Cancels the stream (or the backoff wait) and joins the library thread; idempotent. No callback
  // runs once it returns. Called from a callback it only requests the stop.
  void stop();

  // Poll mode: moves the oldest queued frame into `out` by swapping (out's old contents and
  // capacity are recycled for later frames, so a steady loop allocates nothing); false when the
  // queue is empty. Never blocks beyond a short lock. Always false in callback mode.
  bool poll(guff::v1::Frame& out, FrameMeta* meta = nullptr);
  // As poll(), waiting up to `timeout` for a frame; false on timeout or once the subscription has
  // stopped and the queue is empty.
  bool wait_for(guff::v1::Frame& out, std::chrono::nanoseconds timeout, FrameMeta* meta = nullptr);

  // POSE_STATE acknowledgements (docs/sdk.md "Sampling locally"). A frame holding POSE_STATE
  // records is acknowledged when it is handed over — once the callback returns, or (sent by the
  // library thread after its next read) once poll() / wait_for() gives it out — so the server
  // deltas against frames the application has seen; feed
  // every frame you get to your LocalSampler. When LocalSampler::receive says kNoBaseline, call
  // report_missing_baseline(): the server sends absolute records until a newer frame is
  // acknowledged. (POSE_JOINTS_QUANTIZED_DELTA needs none of this: the subscription resolves it.)
  void report_missing_baseline();
  // Waits up to `timeout` for the subscription to stop; whether it has.
  bool wait_stopped(std::chrono::nanoseconds timeout) const;

  // Live changes. Each remembers the value (every later stream is opened with it) and, while a
  // stream is open, sends a report carrying only that setting; a value equal to the current one
  // sends nothing. False, and nothing changes, for a value the protocol refuses (fps not in
  // (0, kMaxStreamFps], more than kMaxInterestIds ids, a radius not > 0, a non-finite centre,
  // an unknown format).
  bool set_fps(double fps);
  bool set_interest(const Interest& interest);
  bool set_format(guff::v1::PoseFormat format);
  bool set_max_kbps(uint32_t kbps);  // 0 or [kMinBudgetKbps, kMaxBudgetKbps]
  bool set_view(const View& view);   // finite, half_angle in [0, pi]
  StreamSettings settings() const;

  SubscriptionState state() const;
  // The status the last stream ended with (OK before any has ended; CANCELLED after stop()).
  grpc::Status last_status() const;
  Stats stats() const;

 private:
  class Impl;  // client/lib/src/subscription_impl.h
  explicit Subscription(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Whether a stream that ended with `code` is reopened (the list in the header comment).
bool retryable(grpc::StatusCode code);

}  // namespace guff::client
