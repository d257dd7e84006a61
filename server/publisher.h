#pragma once
// Publisher: after each tick, which streams are due, what each sees and the frames they get.
// No gRPC here: the input is the World and plain stream descriptions, the output goes to a
// FrameSink (the server's stream registry, or a test).
//
// One publish() is four phases:
//   1. plan (the calling thread): each stream's frame grid (playback::ObserverClock over the
//      world clock at the tick rate) says whether it is due; a stream whose rate changed is due
//      at once and restarts its grid there, so a new rate takes effect within one of its frames.
//      The interest filter picks the characters and a due stream's cost is estimated from them
//      (bytes per character by format). Fair share: deficit round robin over those bytes within
//      PublisherLimits::tick_bytes, so a stream that asks for more than its share skips frames
//      (its drops say so) and every other stream's frames are made as if it were not there. A
//      skipped stream's picks are not encoded. Each (character, format, observed clock) of the
//      served streams is one encoding, shared by every stream that needs it (encode once).
//   2. encode (the pool): each distinct encoding once, with per-thread scratch (World reads and
//      World::sample_observed / World::skin with caller scratch are safe from several threads
//      between ticks), timed per format.
//   3. serialize (the pool): each encoding once, as a Frame.characters record, into the tick's
//      SharedBytes (the layout is fixed on the calling thread from the encodings' sizes).
//   4. build (the pool): each served stream's frame head and tail, and its list of ranges (a
//      run of records that lie next to each other is one range), handed to the sink.
//
// Threads: publish() is called by the World's owner between ticks (nothing else touches the
// World meanwhile); it returns when every frame has been handed to the sink. Memory: all
// buffers are kept and reused, so a warm publish() allocates nothing (tests/server).

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/thread_pool.h"
#include "guff/v1/guff.pb.h"
#include "guff/wire/anim_state_history.h"
#include "guff/wire/header_history.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/joints_history.h"
#include "guff/world/world.h"
#include "server_limits.h"
#include "type_catalogue.h"

namespace guff::server {

// Which characters a stream sees.
struct Interest {
  enum class Kind : uint8_t { kAll, kIds, kRadius };
  Kind kind = Kind::kAll;
  std::vector<world::CharacterId> ids;  // kIds: ascending, unique
  Vec3 centre{0.0f};                    // kRadius
  float radius = 0.0f;
};

// What a stream asked for (its reports, checked: rpc_validation.h).
struct StreamSettings {
  double fps = 0.0;  // 0: nothing asked yet (never due)
  Interest interest;
  guff::v1::PoseFormat format = guff::v1::POSE_NONE;
  bool decodes_every_frame = false;  // ClientReport.decodes_every_frame
  bool compact_header = false;       // ClientReport.compact_header (delta formats)
  uint32_t max_kbps = 0;             // ClientReport.max_kbps (0: no budget)
  // ClientReport.view: the eye the budget's distances are measured from, and the view cone.
  bool has_view = false;
  Vec3 eye{0.0f};
  Vec3 forward{0.0f};            // unit length, or zero: no cone
  float cos_half_angle = -1.0f;  // a character is in view when cos(angle from forward) >= this
};

// The publisher's bookkeeping for one stream across ticks; the caller keeps it with the stream
// (a new stream starts with the default): its frame grid and its cost account.
struct StreamSchedule {
  double fps = 0.0;         // the rate the grid below is for
  int64_t last_frame = -1;  // the last frame index of that grid that was sent
  // Fair share (deficit round robin over bytes): each due tick adds the tick's quantum; a frame
  // whose estimated size exceeds the deficit is skipped (a drop) and the deficit carries over.
  double deficit = 0.0;
  bool refused = false;  // the publisher refused the stream (FrameSink::refuse); no more frames
  // The account (ServerStats reports the costliest streams).
  uint64_t frames = 0;            // frames sent
  uint64_t skipped = 0;           // frames skipped for the fair share (counted in Frame.drops)
  uint64_t bytes = 0;             // bytes of the frames sent
  uint64_t character_frames = 0;  // characters in the frames sent
  uint64_t encode_ns = 0;         // encode CPU of its picks, each encoding's time split among its sharers
  uint32_t characters = 0;        // its picks the last time it was due
  uint64_t deferred = 0;          // characters its budget left out of the frames sent
};
// A delta stream's record of what it sent (docs/network.md "Acknowledgements"): its last
// limits::kDeltaHistoryFrames frames' codes (at most limits::kMaxDeltaHistoryJoints joints per
// frame), so that a frame the client acknowledges can be the baseline of the next ones.
struct DeltaHistory {
  net::JointsHistory sent{limits::kDeltaHistoryFrames, limits::kMaxDeltaHistoryJoints};
  // POSE_STATE's: the states sent (at most limits::kMaxStateHistoryCharacters per frame).
  net::AnimStateHistory states{limits::kDeltaHistoryFrames, limits::kMaxStateHistoryCharacters};
  // Compact-header streams: each frame's headers (the baselines of the next frames' headers).
  net::HeaderHistory headers{limits::kDeltaHistoryFrames, limits::kMaxStateHistoryCharacters};
  uint64_t missing_seen = 0;  // the client's missing-baseline reports acted on
  uint64_t keys = 0;          // records sent as keys / as deltas (tests, stats)
  uint64_t deltas = 0;
};

// A budgeted stream's account (ClientReport.max_kbps; docs/network.md "Bandwidth budget"): a
// token bucket of bytes and a priority accumulator per character of its interest.
struct BudgetState {
  struct Entry {
    world::CharacterId id;
    float accumulated;   // weight accumulated since it was last sent
    uint32_t bytes;      // its last record's size on this stream (0: never sent)
    bool key;            // delta formats: that record was a key (absolute)
    uint64_t sent_tick;  // the tick it was last sent in (0: never)
    uint32_t state;      // its state, sequence and following sequence as last sent: a change
    uint32_t sequence;   // of any of them is sent before every unchanged character
    int32_t following;
    uint64_t waiting_since;  // the tick it became new or changed and unsent (0: none)
  };
  std::vector<Entry> entries;   // ascending id: the interest as of the last frame sent
  std::vector<Entry> proposed;  // the plan's entries, which become `entries` when its frame is served
  uint32_t max_kbps = 0;        // the budget the bucket below is for
  double tokens = 0.0;          // bytes the stream may still send (negative: an overshoot being paid back)
  // Delta formats: the stream's recent key and delta record sizes (moving averages; 0: none yet),
  // the estimates for a character whose next record is a key, or a delta after a key.
  float key_bytes = 0.0f, delta_bytes = 0.0f;
  double last_time = -1.0;  // world time of the last refill
  // The frames of the last second (world time, bytes with framing), for Frame.budget_kbps.
  struct Sent {
    double time;
    uint32_t bytes;
  };
  std::vector<Sent> window;  // a ring of limits::kMaxReportedFps + 1 slots, allocated on first use
  size_t window_head = 0, window_count = 0;
  uint64_t window_bytes = 0;
};

// One stream as the publisher sees it.
struct StreamDesc {
  StreamSettings settings;
  uint64_t drops = 0;  // frames the transport dropped so far (reported in its frames, with schedule.skipped)
  // Delta formats: the client's newest acknowledged tick and its missing-baseline reports so far.
  uint64_t ack_tick = 0;
  uint64_t missing_baselines = 0;
  // The tick of the last frame the transport started writing (delivered before any later frame).
  uint64_t written_tick = 0;
  StreamSchedule schedule;
  DeltaHistory delta;
  BudgetState budget;
};

// One publish()'s bytes, shared by every frame of that tick: each distinct encoding serialized
// once as a Frame.characters record (tag, length, CharacterFrame bytes) and each due stream's
// frame head (Frame fields 1-4) and tail (field 6). A frame is a list of ranges of it, so a
// stream's frame costs a few range entries, not a copy (docs/wire-format.md "Frame assembly").
// Reference counted: the publisher holds one reference while it fills the bytes; a sink that
// keeps ranges beyond frame_ready (gRPC's writes) takes its own with ref() and drops it with
// unref(), on any thread. The last unref returns the buffer to its publisher's pool, where its
// capacity is reused, so a warm publish() allocates nothing. The bytes never change while any
// reference is held.
class SharedBytes {
 public:
  const uint8_t* data() const { return bytes_.data(); }
  size_t size() const { return size_; }
  void ref() const { refs_.fetch_add(1, std::memory_order_relaxed); }
  void unref() const;

 private:
  friend class Publisher;
  friend class BytesPool;
  explicit SharedBytes(class BytesPool* pool) : pool_(pool) {}
  std::vector<uint8_t> bytes_;  // capacity kept across uses
  size_t size_ = 0;
  mutable std::atomic<int> refs_{0};
  class BytesPool* pool_;
};

// A byte range of a SharedBytes.
struct ByteRange {
  size_t offset;
  size_t length;
};

// One stream's frame: the concatenation of `ranges` of `bytes` is a serialized guff.v1.Frame,
// byte for byte what Frame::SerializeAsString gives for the same fields (tests/server checks it).
// Valid during frame_ready only (take a reference on `bytes` to keep the ranges' bytes).
// ranges[0] is the head (Frame fields 1-4) with the drops known when the frame was built; its
// fields are here too, so that a sink that sends the frame later writes the head anew with the
// losses counted by then (Frame.drops = skipped + the transport's drops before it: see
// write_frame_head in stream_registry.h).
struct WireFrame {
  const SharedBytes* bytes = nullptr;
  std::span<const ByteRange> ranges;
  size_t size = 0;  // sum of the ranges' lengths
  uint64_t tick = 0;
  uint32_t characters = 0;
  double server_time = 0.0;
  int64_t sampled_unix_ns = 0;
  uint64_t skipped = 0;  // the stream's frames skipped for the fair share before this one
};

// Appends the frame's bytes to `out` (tests, and callers that want one buffer).
void append_bytes(const WireFrame& frame, std::string& out);

// Copies every field of `from` into `to` (kCharacterFrameFields of them) without clearing `to`
// first, so its position and pose storage are reused.
void copy_character_frame(const guff::v1::CharacterFrame& from, guff::v1::CharacterFrame& to);
inline constexpr int kCharacterFrameFields = 13;  // tests/server checks it against the proto

// Why the publisher refused a stream (it sends it no more frames; the sink ends it).
struct Refusal {
  enum class Kind : uint8_t { kTooManyVertexCharacters, kFrameTooLarge };
  Kind kind;
  size_t characters;  // the stream's picks this tick
  size_t bytes;       // kFrameTooLarge: the frame's size
  guff::v1::PoseFormat format;
};

// Where frames go. frame_ready is called on the pool's threads, at most once per stream and
// publish(), concurrently for different streams; refuse on the calling thread (a limit seen when
// planning) or on the pool (a frame found too large when built), at most once per stream ever;
// begin once per publish() that has frames, on the calling thread, before any frame_ready.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void begin(const SharedBytes&) {}
  virtual void frame_ready(size_t stream, const WireFrame& frame) = 0;
  // streams[stream] gets no frame, now or later (the publisher marks it refused).
  virtual void refuse(size_t stream, const Refusal& why) = 0;
};

struct PublishStats {
  size_t due_streams = 0;
  size_t encodings = 0;         // distinct encodings made
  size_t character_frames = 0;  // characters in the frames handed to the sink
  size_t bytes = 0;             // bytes of those frames
  size_t skipped = 0;           // due frames skipped for the fair share
};

// The publisher's bounds (server_limits.h has the defaults and docs/network.md the table).
struct PublisherLimits {
  size_t tick_bytes;             // fair-share budget: estimated frame bytes per tick over all streams
  size_t max_frame_bytes;        // a frame larger than this is refused (the transport's message limit)
  size_t max_vertex_characters;  // characters one stream may watch in a vertex format
  static PublisherLimits defaults();
};

// Encode CPU per pose format (index: guff.v1.PoseFormat, every value up to POSE_STATE), over the
// Publisher's life.
inline constexpr int kPoseFormats = guff::v1::PoseFormat_MAX + 1;
struct FormatTimes {
  uint64_t encode_ns[kPoseFormats] = {};
  uint64_t encodings[kPoseFormats] = {};
};

class Publisher {
 public:
  // `types` describes the World's types (frames carry its indices); `tick_rate` is the World's
  // ticks per second (the streams' frame grids are over it); `pool` (may be null: the caller
  // alone) is the one the World ticks on. All must outlive the Publisher.
  Publisher(const TypeCatalogue& types, double tick_rate, ThreadPool* pool,
            PublisherLimits limits = PublisherLimits::defaults());
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // One tick's frames (see above). `streams` is updated (schedules); `sampled_unix_ns` is the
  // frames' wall-clock stamp.
  PublishStats publish(const world::World& world, std::span<StreamDesc> streams, int64_t sampled_unix_ns,
                       FrameSink& sink);

  // Encodings made over the Publisher's life (ServerStats.encodes).
  uint64_t encodes() const { return encodes_; }
  // Encode time per format over the Publisher's life (summed over the pool's threads).
  FormatTimes format_times() const;

  // One distinct encoding: a character as an observer at `fps` sees it in `format`.
  struct Job {
    world::CharacterId id;
    guff::v1::PoseFormat format;
    double fps;
    bool own_pose;  // the observer's clock is the tick's own (the usual case): fps does not matter
  };

 private:
  struct Due {
    uint32_t stream;
    uint32_t begin, end;  // its picks: picks_[begin, end), in frame order
    uint64_t drops;
    double fps;   // the stream's served rate (Frame.fps)
    size_t head;  // offset of its head and tail area in the tick's bytes
    // Budgeted streams: the ids it defers, as Frame.deferred_id_gaps, deferred_[deferred_begin, deferred_end).
    bool budgeted = false;
    uint32_t deferred_begin = 0, deferred_end = 0;
    size_t area = 0;  // its head and tail area's size
  };
  // A budgeted stream's candidate (plan, pass 1).
  struct Candidate {
    world::CharacterId id;
    uint32_t pick;  // index into pick_jobs_
    float weight;
    uint32_t state, sequence;
    int32_t following;
    uint32_t estimate;  // its record's estimated bytes
    float accumulated;  // its weight summed since last sent, this frame's included
    float priority;     // the order within its tier (publisher_budget.cpp)
    uint64_t waiting_since;
    uint8_t tier;  // publisher_budget.cpp: changed (or new), expiring, other
    bool chosen;
  };
  struct Scratch {
    std::vector<Transform> local, model;
    std::vector<Vec3> vertices;
    world::SkinScratch skin;
    world::ObserveScratch observe;
    guff::v1::Frame head, tail;
    uint64_t encode_ns[kPoseFormats] = {};
    uint64_t encodings[kPoseFormats] = {};
  };
  // (character, format, observed clock) -> job index; open addressing, reused across ticks.
  class JobIndex {
   public:
    void clear();
    // The job index of `job`'s key; `fresh` when it was absent (then `next` was stored).
    uint32_t find_or_insert(const Job& job, uint32_t next, bool* fresh);

   private:
    struct Slot {
      world::CharacterId id;
      int32_t format;
      double fps;
      uint32_t value;
      uint32_t stamp;
    };
    void grow();
    std::vector<Slot> slots_;
    uint32_t stamp_ = 0;
    size_t count_ = 0;
  };

  void plan(const world::World& world, std::span<StreamDesc> streams, FrameSink& sink);
  size_t estimate(const world::CharacterView& v, guff::v1::PoseFormat format) const;
  // A budgeted stream's frame (publisher_budget.cpp): refills its bucket, orders candidates_ by
  // priority (changes first), keeps in pick_jobs_[d.begin, d.end) those that fit, in their order,
  // lists the rest in deferred_ and proposes the accumulators; returns the frame's estimated bytes.
  Candidate candidate(const StreamSettings& s, const world::CharacterView& v, uint32_t pick, size_t estimate) const;
  size_t select_budgeted(const world::World& world, StreamDesc& s, Due& d);
  // After a budgeted frame is built: its cost (`size` bytes) and its records' sizes.
  void account_budgeted(const world::World& world, size_t k, size_t size);
  void encode(const world::World& world, const Job& job, Scratch& scratch, guff::v1::CharacterFrame& out,
              std::span<net::JointCode> codes, world::AnimState* state, bool* state_ok) const;
  // A delta stream's records (due_[k]): each pick a key or a delta against its acknowledged
  // baseline, into pick_frames_; then this frame goes into the stream's history. POSE_STATE
  // streams likewise (absolute records or deltas against the acknowledged frame's states).
  void encode_deltas(const world::World& world, size_t k);
  // A compact-header stream's pick (encode_deltas): rec's header fields become its `header`
  // record, against its header in the newest frame the client holds (none: absolute).
  void compact_header(DeltaHistory& h, guff::v1::CharacterFrame& rec, uint32_t slot, uint64_t tick);
  void reserve_record(std::string& pose) const;
  void note_record(size_t size);
  std::atomic<size_t> high_record_{0};  // the largest delta or state record's pose so far
  mutable std::atomic<size_t> high_encoding_[kPoseFormats] =
      {};  // the largest shared encoding's pose so far, per format
  void build(const world::World& world, size_t k, int64_t sampled_unix_ns, Scratch& scratch, FrameSink& sink);

  const TypeCatalogue& types_;
  double tick_rate_;
  ThreadPool* pool_;
  PublisherLimits limits_;
  uint64_t encodes_ = 0;
  class BytesPool* bytes_pool_;  // shared with the SharedBytes still referenced; see ~Publisher
  // One publish()'s plan (reused: cleared, never shrunk).
  std::vector<world::CharacterId> ids_;
  std::vector<Job> jobs_;
  std::vector<guff::v1::CharacterFrame> encodings_;  // encodings_[i] is jobs_[i]'s; grows only
  std::vector<uint32_t> sharers_;                    // streams sharing jobs_[i]
  std::vector<uint64_t> job_ns_;                     // jobs_[i]'s encode time
  std::vector<size_t> record_offset_;                // jobs_[i]'s record in the tick's bytes
  std::vector<size_t> record_length_;
  // Delta formats: each delta job's codes (job_codes_[job_code_offset_[i], + joints)), and the
  // per-stream records of delta streams' picks (pick_slot_[p] indexes pick_frames_ and the
  // pick_offset_ / pick_length_ of its record in the tick's bytes; kNoSlot for a shared record).
  std::vector<net::JointCode> job_codes_;
  std::vector<world::AnimState> job_states_;  // POSE_STATE jobs' states (frozen poses view the World)
  std::vector<uint8_t> job_state_ok_;
  std::vector<uint32_t> job_code_offset_;
  std::vector<uint32_t> pick_slot_;
  std::vector<guff::v1::CharacterFrame> pick_frames_;  // grows only
  // A pick slot's position while its record is compact (protobuf would free it; kept for reuse).
  std::vector<std::unique_ptr<guff::v1::Vec3>> pick_spare_;
  std::vector<size_t> pick_offset_, pick_length_;
  std::vector<uint8_t> pick_key_;    // a delta stream's pick was sent as a key (absolute record)
  std::vector<uint32_t> delta_due_;  // the due_ indices of delta streams
  std::vector<uint32_t> picks_;
  std::vector<Candidate> candidates_;  // a budgeted stream's, reused
  std::vector<uint32_t> cand_order_;
  std::vector<world::CharacterId> deferred_;  // the due budgeted streams' deferred ids
  std::vector<Due> due_;
  std::vector<ByteRange> ranges_;  // due_[k]'s ranges start at due_[k].begin + 2 k
  std::vector<StreamDesc*> due_streams_;
  std::vector<Job> pick_jobs_;  // pass 1's picks, before sharing
  std::vector<size_t> demand_;  // due_[k]'s estimated bytes
  std::vector<uint32_t> order_;
  size_t skipped_ = 0;
  std::vector<uint8_t> refused_;  // due_[k] refused at build (frame too large)
  std::vector<size_t> frame_bytes_;
  SharedBytes* bytes_ = nullptr;  // this publish()'s
  JobIndex index_;
  std::vector<Scratch> scratch_;  // one per pool thread
};

}  // namespace guff::server
