#pragma once
// Publisher: after each tick, which streams are due, what each sees and the frames they get.
// No gRPC here: the input is the World and plain stream descriptions, the output goes to a
// FrameSink (the server's stream registry, or a test).
//
// One publish() is three phases, each a separate step so that a fairness scheduler (per-stream
// cost accounts, deficit round robin) can sit between plan and encode later:
//   1. plan (the calling thread): each stream's frame grid (playback::ObserverClock over the
//      world clock at the tick rate) says whether it is due; a stream whose rate changed is due
//      at once and restarts its grid there, so a new rate takes effect within one of its frames.
//      The interest filter picks the characters; each (character, format, observed clock) is one
//      encoding, shared by every stream that needs it (encode once, fan out). A due stream's cost
//      (its picks) is known here.
//   2. encode (the pool): each distinct encoding once, with per-thread scratch (World reads and
//      World::sample_observed / World::skin with caller scratch are safe from several threads
//      between ticks).
//   3. build (the pool): each due stream's frame, filled in a frame its sink lends.
//
// Threads: publish() is called by the World's owner between ticks (nothing else touches the
// World meanwhile); it returns when every frame has been handed to the sink. Memory: all
// buffers are kept and reused, so a warm publish() allocates nothing (tests/server).

#include <cstdint>
#include <span>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/thread_pool.h"
#include "guff/v1/guff.pb.h"
#include "guff/world/world.h"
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
};

// The publisher's bookkeeping for one stream across ticks; the caller keeps it with the stream
// (a new stream starts with the default). A fairness scheduler's account would live here.
struct StreamSchedule {
  double fps = 0.0;         // the rate the grid below is for
  int64_t last_frame = -1;  // the last frame index of that grid that was sent
};

// One stream as the publisher sees it.
struct StreamDesc {
  StreamSettings settings;
  uint64_t drops = 0;  // frames the stream dropped so far (reported in its frames)
  StreamSchedule schedule;
};

// A frame the sink owns and the publisher fills, reused from tick to tick. Characters a smaller
// frame does not need are parked in `spare` (protobuf's Clear would free their positions), so
// filling allocates nothing once the buffer has held a frame as large.
struct FrameBuffer {
  FrameBuffer() = default;
  ~FrameBuffer();
  FrameBuffer(const FrameBuffer&) = delete;
  FrameBuffer& operator=(const FrameBuffer&) = delete;

  // Makes frame.characters() hold exactly n characters (their contents are stale).
  void resize(int n);

  guff::v1::Frame frame;
  std::vector<guff::v1::CharacterFrame*> spare;  // owned
};

// Copies every field of `from` into `to` (kCharacterFrameFields of them) without clearing `to`
// first, so its position and pose storage are reused.
void copy_character_frame(const guff::v1::CharacterFrame& from, guff::v1::CharacterFrame& to);
inline constexpr int kCharacterFrameFields = 12;  // tests/server checks it against the proto

// Where frames go. frame_for and frame_ready are called on the pool's threads, at most once each
// per stream and publish(), concurrently for different streams.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // A buffer for streams[stream] to fill (the publisher overwrites all of its frame; the sink
  // keeps ownership), or null to skip the stream this time (it is going away).
  virtual FrameBuffer* frame_for(size_t stream) = 0;
  // The buffer frame_for(stream) lent, filled.
  virtual void frame_ready(size_t stream, FrameBuffer* buffer) = 0;
};

struct PublishStats {
  size_t due_streams = 0;
  size_t encodings = 0;  // distinct encodings made
};

class Publisher {
 public:
  // `types` describes the World's types (frames carry its indices); `tick_rate` is the World's
  // ticks per second (the streams' frame grids are over it); `pool` (may be null: the caller
  // alone) is the one the World ticks on. All must outlive the Publisher.
  Publisher(const TypeCatalogue& types, double tick_rate, ThreadPool* pool);

  // One tick's frames (see above). `streams` is updated (schedules); `sampled_unix_ns` is the
  // frames' wall-clock stamp.
  PublishStats publish(const world::World& world, std::span<StreamDesc> streams, int64_t sampled_unix_ns,
                       FrameSink& sink);

  // Encodings made over the Publisher's life (ServerStats.encodes).
  uint64_t encodes() const { return encodes_; }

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
    double fps;  // the stream's served rate (Frame.fps)
  };
  struct Scratch {
    std::vector<Transform> local, model;
    std::vector<Vec3> vertices;
    world::SkinScratch skin;
    world::ObserveScratch observe;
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

  void plan(const world::World& world, std::span<StreamDesc> streams);
  void encode(const world::World& world, const Job& job, Scratch& scratch, guff::v1::CharacterFrame& out) const;
  void build(const world::World& world, const Due& due, int64_t sampled_unix_ns, FrameSink& sink) const;

  const TypeCatalogue& types_;
  double tick_rate_;
  ThreadPool* pool_;
  uint64_t encodes_ = 0;
  // One publish()'s plan (reused: cleared, never shrunk).
  std::vector<world::CharacterId> ids_;
  std::vector<Job> jobs_;
  std::vector<guff::v1::CharacterFrame> encodings_;  // encodings_[i] is jobs_[i]'s; grows only
  std::vector<uint32_t> picks_;
  std::vector<Due> due_;
  JobIndex index_;
  std::vector<Scratch> scratch_;  // one per pool thread
};

}  // namespace guff::server
