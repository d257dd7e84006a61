#pragma once
// guff::client::Interpolator — the pose of character `id` at the application's own render time,
// interpolated between the frames a stream delivered. docs/sdk.md "Decoding and interpolation".
//
// Feed it every Frame with its local receive time (push), ask for a character at a render time
// (sample). Both times are the caller's steady clock in nanoseconds (std::chrono::steady_clock, the
// clock the subscription stamps received_steady_ns with); only differences matter.
//
// Timeline. Poses are functions of the server's world time (Frame.server_time). ServerClock
// estimates server_time - local_time from the frames and their receive times; a render time T is
// sampled at server time  s = T + offset - delay.
//
// Clock estimator (ServerClock). Each frame gives o = server_time - receive_time, which is the true
// clock offset minus that frame's one-way delay, so the largest o seen belongs to the fastest
// frame. The estimate follows that maximum: offset = max(o, offset - follow_rate * elapsed), i.e.
// it jumps up at once to a faster frame and otherwise sinks slowly (follow_rate, default 0.5 ms per
// second), so jitter and a late burst (frames that are only late: smaller o) do not move it. When
// every frame for a whole window (default 1 s, at least 8 frames, counted from the first of them)
// has o below offset - slack, the base delay has grown (a new route, a server whose ticks run
// late): the estimate drops to those frames' largest o, one window after the change. A server restart or a time jump
// resets it (and forgets every character): server_time going back, or o jumping above the estimate by more than
// reset_seconds. The estimate therefore tracks the minimum one-way delay; with frames delayed by L0 + j (j >= 0 jitter)
// it settles within the smallest recent j of (true offset - L0), and the sampled time lags the server by L0 + delay.
// Frame.sampled_unix_ns is not used: a server wall clock cannot be compared with a local steady
// clock without a synchronised wall clock on both ends.
//
// Delay: InterpolatorOptions.delay_seconds when > 0, else delay_frames (default 2) intervals of the
// stream, 1 / Frame.fps of the newest frame (the spacing of the last two frames when fps is 0). Two
// intervals absorb up to one interval of jitter before the sampled time passes the newest frame.
//
// Sampling (per character; a small ring of the last ring_frames frames):
// * between two frames a, b (a.time <= s <= b.time, u = (s - a.time) / (b.time - a.time)): joints'
//   translations lerp and rotations slerp along the SHORTEST arc (guff::slerp negates b when
//   a . b < 0: the quantized format rebuilds its dropped component as positive, so neighbouring
//   frames may hold opposite signs of the same rotation); position lerps; heading turns by the
//   shortest angle; Frame.clock lerps. The discrete fields (state, sequence, frame, following,
//   blend weight) are frame a's (b's at u = 1): what the server had at the last frame not after s.
//   When the state or sequence differs between a and b the joints are still interpolated (the
//   server blends transitions) and SampleInfo says so.
// * past the newest frame b (previous frame p): extrapolated along p -> b for at most
//   max_extrapolation_frames (<= 1) stream intervals (SampleInfo.extrapolated); beyond that the pose
//   HOLDS where extrapolation stopped (SampleInfo.clamped), so the image does not snap back; a lone
//   frame is held as it is (clamped).
// * before the oldest frame kept: that frame, held (clamped).
// * a joint format's frames carry poses; POSE_NONE and the vertex formats carry none here (the
//   transform, clock and discrete fields are still interpolated; CharacterPose.has_pose false).
//
// Error bound (tests/client/interpolation_accuracy_test.cpp measures and asserts each part; the
// numbers are in docs/sdk.md). Interpolating adds no error of its own beyond the format's: at any
// sampled time each joint's interpolated rotation is within kMaxRotationError / cos(phi / 4) (phi:
// the joint's rotation from frame a to b; 1.008 x for phi = 0.5 rad) of the same interpolation of the
// exact poses, and each translation component within the larger of a's and b's bounds
// (R x kTranslationErrorOfRange when sent, kStaticTolerance when not); the float formats add
// nothing. Against the authoritative pose at the sampled server time two terms add that no client
// can remove: (b) the motion's own departure from a slerp / lerp between frames 1 / fps apart (for
// the soldier's run and attack at 30 fps up to 0.08 rad per joint and 1.3 units at a joint of the
// 72-unit soldier; 0.32 units at 60 fps), and (c) the clock estimate's error times the joint's speed (the
// estimate stays within the jitter of the fastest frames: < 1 ms for 5 ms of jitter).
//
// Memory: at most max_characters characters (default 1024), each a ring of ring_frames + 1 poses
// of its type's joints (28 bytes a joint: 9 x 80 joints = 20 KB). A character absent from every
// frame for forget_after seconds of server time (default 2) is forgotten (a budgeted stream's
// deferred characters, Frame.deferred_id_gaps, are not absent: they hold their last pose, as past
// the newest frame above, until their next record); when the cap is reached
// a new character evicts the one seen longest ago if that one was not in the current frame, and is
// otherwise dropped (stats().dropped). Allocation: a slot's ring is allocated the first time it
// holds a type that large; a new character takes the slot the latest forgotten or evicted one
// left. So push and sample allocate nothing once as many characters as will be tracked at once
// have been (each slot has met its type) and each CharacterPose has met its joint count.
//
// Threads: push and sample may be called from different threads (the subscription's and the
// render thread); each call takes an internal mutex for its duration (push: O(characters x
// joints); sample: O(joints)). The TypeTable is shared and must not change while in use.

#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "guff/base/math.h"
#include "guff/client/types.h"
#include "guff/v1/guff.pb.h"

namespace guff::client {

struct ClockOptions {
  double follow_rate = 0.0005;  // seconds per second the estimate may sink between fast frames
  double window = 1.0;          // seconds (local) of slower frames that prove a grown base delay
  int window_frames = 8;        // and at least this many of them
  double slack = 0.010;         // seconds below the estimate each of those frames must be
  double reset_seconds = 0.5;   // o above the estimate by more than this: a time jump (reset)
};

// The server clock estimate described above. Not synchronised (Interpolator locks around it).
class ServerClock {
 public:
  explicit ServerClock(ClockOptions options = {}) : options_(options) {}
  enum class Update : uint8_t { kFirst, kTracked, kReset };
  // One frame: its server_time and local receive time (seconds on any fixed local origin).
  Update observe(double server_time, double local_time);
  bool valid() const { return valid_; }
  double offset() const { return offset_; }  // estimated server_time - local_time
  double server_time(double local_time) const { return local_time + offset_; }
  int resets() const { return resets_; }
  void clear();

 private:
  void start(double o, double server_time, double local_time);
  ClockOptions options_;
  bool valid_ = false;
  double offset_ = 0.0;
  double last_local_ = 0.0, last_server_ = 0.0;
  double window_start_ = 0.0, window_max_ = -std::numeric_limits<double>::infinity();
  int window_count_ = 0;
  int resets_ = 0;
};

struct InterpolatorOptions {
  double delay_seconds = 0.0;             // > 0: the render delay in seconds
  double delay_frames = 2.0;              // otherwise: this many stream intervals
  double max_extrapolation_frames = 1.0;  // in [0, 1] stream intervals past the newest frame
  int ring_frames = 8;                    // frames kept per character, [2, 64]
  size_t max_characters = 1024;           // characters tracked at once, [1, 1 << 20]
  double forget_after = 2.0;              // seconds of server time absent before a character is forgotten
  ClockOptions clock;
};

// A character at a sampled time. Caller-owned and reused: `local` grows to the type's joint count
// on first use and keeps its capacity.
struct CharacterPose {
  uint32_t id = 0;
  uint32_t type_index = 0;
  const TypeInfo* type = nullptr;
  bool has_pose = false;         // local holds joints (a joint format was streamed)
  std::vector<Transform> local;  // parent-relative joints (pose.h local_to_model for model space)
  Vec3 position{0.0f};           // world position of the model origin
  float heading = 0.0f;          // radians about +Z
  double clock = 0.0;            // CharacterFrame.clock, interpolated
  uint32_t state_index = 0;      // the discrete fields of the frame at or before the sampled time
  uint32_t sequence_index = 0;
  int32_t following_index = -1;
  float blend_weight = 0.0f;
  double frame = 0.0;
  Transform world() const;  // model space -> world space (position, heading about +Z)
};

struct SampleInfo {
  double server_time = 0.0;  // the server time sampled
  double from_time = 0.0;    // server times of the frames used (equal when one frame is held)
  double to_time = 0.0;
  float t = 0.0f;                 // weight of the later frame: [0, 1] interpolating, > 1 extrapolating
  bool extrapolated = false;      // past the newest frame, within max_extrapolation_frames
  bool clamped = false;           // held: past the extrapolation limit, a lone frame, or before the oldest frame
  bool state_changed = false;     // the two frames' state_index differ (joints still interpolated)
  bool sequence_changed = false;  // ... sequence_index differ
  int frames = 0;                 // frames buffered for the character
  double delay = 0.0;             // the render delay in effect (seconds)
};

struct PushResult {
  int accepted = 0;          // characters whose frame entered their ring
  int rejected = 0;          // unknown type_index, malformed pose, or dropped at the character cap
  bool clock_reset = false;  // this frame reset the clock (restart / time jump): every character was forgotten
};

struct InterpolatorStats {
  uint64_t frames = 0;     // frames pushed
  uint64_t rejected = 0;   // characters rejected (unknown type, malformed pose)
  uint64_t stale = 0;      // character frames not newer than the character's newest (ignored)
  uint64_t dropped = 0;    // new characters dropped at the cap
  uint64_t evicted = 0;    // characters evicted by a new one at the cap
  uint64_t forgotten = 0;  // characters forgotten after forget_after
  int clock_resets = 0;
  size_t characters = 0;  // tracked now
  bool clock_valid = false;
  double clock_offset = 0.0;  // server_time - local seconds (local origin: the first push)
  double delay = 0.0;         // seconds
  double interval = 0.0;      // the stream's frame interval (seconds)
};

class Interpolator {
 public:
  explicit Interpolator(std::shared_ptr<const TypeTable> types, InterpolatorOptions options = {});
  ~Interpolator();
  Interpolator(const Interpolator&) = delete;
  Interpolator& operator=(const Interpolator&) = delete;

  // Replaces the types (a reconnect to a server with other types): forgets everything.
  void set_types(std::shared_ptr<const TypeTable> types);
  // Forgets every character and the clock (keeps the buffers).
  void clear();

  PushResult push(const guff::v1::Frame& frame, int64_t received_steady_ns);

  // The character at render time `render_steady_ns` (same clock as push's). False when the id is
  // not tracked or no frame has arrived yet; `out` is then unchanged.
  bool sample(uint32_t id, int64_t render_steady_ns, CharacterPose& out, SampleInfo* info = nullptr) const;
  // The same at an explicit server time (replays, tests; no clock involved).
  bool sample_at(uint32_t id, double server_time, CharacterPose& out, SampleInfo* info = nullptr) const;
  // The server time a render time samples (estimate + delay applied); NaN before the first frame.
  double server_time_at(int64_t render_steady_ns) const;

  // Tracked ids (out is overwritten; it allocates only while it grows).
  void ids(std::vector<uint32_t>& out) const;
  InterpolatorStats stats() const;
  const InterpolatorOptions& options() const { return options_; }

 private:
  struct Slot;
  struct Entry;
  int32_t find(uint32_t id) const;
  int32_t acquire(uint32_t id, double server_time);
  void release(int32_t slot);
  void forget_all();
  double delay_locked() const;
  bool sample_locked(uint32_t id, double server_time, CharacterPose& out, SampleInfo* info) const;

  InterpolatorOptions options_;
  std::shared_ptr<const TypeTable> types_;
  mutable std::mutex mutex_;
  ServerClock clock_;
  bool have_origin_ = false;
  int64_t origin_ns_ = 0;
  double interval_ = 0.0;         // stream interval (seconds), 0 until known
  double last_frame_time_ = 0.0;  // newest Frame.server_time
  bool have_frame_ = false;
  std::vector<Slot> slots_;      // max_characters of them, buffers grown on first use
  std::vector<int32_t> free_;    // free slot indices (a stack)
  std::vector<int32_t> active_;  // slots in use
  std::vector<int32_t> table_;   // open addressing: id -> slot (-1 empty), power of two
  InterpolatorStats stats_;
};

}  // namespace guff::client
