#include "publisher.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <mutex>

#include "guff/playback/timing.h"
#include "guff/rig/mesh.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/anim_state.h"
#include "publisher_internal.h"
#include "server_limits.h"

namespace guff::server {

using namespace detail;  // publisher_internal.h
namespace {

using guff::v1::PoseFormat;

bool wants(const Interest& in, const world::CharacterView& v) {
  switch (in.kind) {
    case Interest::Kind::kAll: return true;
    case Interest::Kind::kIds: return std::binary_search(in.ids.begin(), in.ids.end(), v.id);
    case Interest::Kind::kRadius: {
      const Vec3 d = v.world.translation - in.centre;
      return glm::dot(d, d) <= in.radius * in.radius;
    }
  }
  return false;
}

// Does an observer at `fps` see the character's own tick pose? Yes when it is at least as fast
// as the type's reference rate, or when its grid falls on this tick (the usual case); otherwise
// it sees an earlier one (ARCHITECTURE.md: a = min(1, fps / fps_ref)).
bool sees_own_pose(const world::CharacterView& v, double fps) {
  const playback::ObserverClock observer(fps, v.type->fps_ref());
  return observer.factor() >= 1.0 || v.clock - observer.quantise(v.clock) < 1e-6;
}

}  // namespace

// ---- SharedBytes and its pool ----------------------------------------------------------------
// The publisher's SharedBytes, recycled. Blocks return from any thread (the last unref, often one
// of gRPC's); the pool outlives the Publisher while blocks are out (~Publisher closes it, the last
// block out deletes it).
class BytesPool {
 public:
  SharedBytes* acquire() {
    std::lock_guard lock(mu_);
    if (free_.empty()) {
      ++blocks_;
      free_.reserve(blocks_);  // so recycle() never allocates
      free_.push_back(new SharedBytes(this));
    }
    SharedBytes* b = free_.back();
    free_.pop_back();
    b->refs_.store(1, std::memory_order_relaxed);
    return b;
  }
  void recycle(SharedBytes* b) {
    bool last = false;
    {
      std::lock_guard lock(mu_);
      if (!closed_) {
        free_.push_back(b);
        return;
      }
      delete b;
      last = --blocks_ == 0;
    }
    if (last) delete this;
  }
  void close() {
    bool last = false;
    {
      std::lock_guard lock(mu_);
      closed_ = true;
      for (SharedBytes* b : free_) delete b;
      blocks_ -= free_.size();
      free_.clear();
      last = blocks_ == 0;
    }
    if (last) delete this;
  }

 private:
  std::mutex mu_;
  std::vector<SharedBytes*> free_;
  size_t blocks_ = 0;
  bool closed_ = false;
};

void SharedBytes::unref() const {
  if (refs_.fetch_sub(1, std::memory_order_acq_rel) == 1) pool_->recycle(const_cast<SharedBytes*>(this));
}

void append_bytes(const WireFrame& frame, std::string& out) {
  for (const ByteRange& r : frame.ranges)
    out.append(reinterpret_cast<const char*>(frame.bytes->data() + r.offset), r.length);
}

PublisherLimits PublisherLimits::defaults() {
  return {limits::kFanOutBytesPerTick, static_cast<size_t>(limits::kMaxFrameBytes), limits::kMaxVertexCharacters};
}

void copy_character_frame(const guff::v1::CharacterFrame& from, guff::v1::CharacterFrame& to) {
  to.set_id(from.id());
  to.set_type_index(from.type_index());
  to.set_state_index(from.state_index());
  to.set_sequence_index(from.sequence_index());
  to.set_frame(from.frame());
  to.set_clock(from.clock());
  guff::v1::Vec3* p = to.mutable_position();
  p->set_x(from.position().x());
  p->set_y(from.position().y());
  p->set_z(from.position().z());
  to.set_heading(from.heading());
  to.set_format(from.format());
  to.mutable_pose()->assign(from.pose());
  to.set_following_index(from.following_index());
  to.set_blend_weight(from.blend_weight());
  to.mutable_header()->assign(from.header());  // (empty in a shared encoding; keeps the capacity)
}

// ---- Publisher -----------------------------------------------------------------------------------
namespace {

bool vertex_format(PoseFormat f) { return f == guff::v1::POSE_VERTICES_F32 || f == guff::v1::POSE_VERTICES_Q16; }

uint8_t* put_varint(uint64_t v, uint8_t* p) {
  while (v >= 0x80) {
    *p++ = static_cast<uint8_t>(v | 0x80);
    v >>= 7;
  }
  *p++ = static_cast<uint8_t>(v);
  return p;
}

// v = n copies of x; a vector that must grow does so by half again (assign() would allocate
// exactly n each time a frame is larger than any before, as a budget's frames vary).
template <class T>
void refill(std::vector<T>& v, size_t n, T x) {
  if (v.capacity() < n) v.reserve(n + n / 2);
  v.assign(n, x);
}

constexpr uint8_t kCharactersTag = (5 << 3) | 2;  // Frame.characters, length-delimited
constexpr size_t kHeadArea = 64;                  // a frame's head (fields 1-4, <= 42 bytes) and tail (field 6, 9)

}  // namespace

Publisher::Publisher(const TypeCatalogue& types, double tick_rate, ThreadPool* pool, PublisherLimits limits)
    : types_(types),
      tick_rate_(tick_rate),
      pool_(pool),
      limits_(limits),
      bytes_pool_(new BytesPool),
      scratch_(static_cast<size_t>(pool ? pool->size() : 1)) {}

Publisher::~Publisher() { bytes_pool_->close(); }

FormatTimes Publisher::format_times() const {
  FormatTimes t;
  for (const Scratch& s : scratch_)
    for (int f = 0; f < kPoseFormats; ++f) {
      t.encode_ns[f] += s.encode_ns[f];
      t.encodings[f] += s.encodings[f];
    }
  return t;
}

size_t Publisher::estimate(const world::CharacterView& v, PoseFormat format) const {
  // The record without its pose is at most ~70 bytes; the pose by format (pose_codec.h).
  constexpr size_t kFixed = 72;
  const size_t joints = static_cast<size_t>(v.type->num_joints());
  switch (format) {
    case guff::v1::POSE_LOCAL_F32:
    case guff::v1::POSE_MODEL_F32: return kFixed + joints * 28;
    case guff::v1::POSE_JOINTS_QUANTIZED:
      return kFixed + joints * 4;  // ~3.99 bytes per joint
    // Keys are about POSE_JOINTS_QUANTIZED's size, deltas 0.3 to 1.3 bytes per joint.
    case guff::v1::POSE_JOINTS_QUANTIZED_DELTA: return kFixed + joints * 2;
    case guff::v1::POSE_VERTICES_F32:
    case guff::v1::POSE_VERTICES_Q16: {
      const Mesh* mesh = v.type->mesh();
      const size_t n = mesh == nullptr ? 0 : static_cast<size_t>(mesh->num_vertices());
      return kFixed + 24 + n * (format == guff::v1::POSE_VERTICES_F32 ? 12 : 6);
    }
    default: return kFixed;
  }
}

void Publisher::plan(const world::World& world, std::span<StreamDesc> streams, FrameSink& sink) {
  jobs_.clear();
  picks_.clear();
  due_.clear();
  due_streams_.clear();
  pick_jobs_.clear();
  demand_.clear();
  deferred_.clear();
  index_.clear();
  // The streams' grids are over the world clock counted in ticks: a stream at `fps` observes it
  // as a character at fps observes its fps_ref clock (playback/timing.h).
  const double ticks = world.time() * tick_rate_;
  bool listed = false;
  // Pass 1: the due streams, their picks (as jobs, not yet shared) and their estimated bytes.
  for (size_t i = 0; i < streams.size(); ++i) {
    StreamDesc& s = streams[i];
    const double fps = s.settings.fps;
    if (fps <= 0.0 || s.schedule.refused) continue;
    const playback::ObserverClock grid(fps, tick_rate_);
    if (fps != s.schedule.fps) {  // a new rate restarts the grid now
      s.schedule.fps = fps;
      s.schedule.last_frame = grid.frame_index(ticks) - 1;
    }
    if (!grid.due(ticks, s.schedule.last_frame)) continue;
    // An id list is looked up id by id (a client watching 50 of 10,000 characters costs 50
    // lookups, not 10,000 comparisons); all and radius walk the world in update order.
    const bool by_id = s.settings.interest.kind == Interest::Kind::kIds;
    if (!by_id && !listed) {
      world.character_ids(ids_);
      listed = true;
    }
    const std::vector<world::CharacterId>& candidates = by_id ? s.settings.interest.ids : ids_;
    Due d{static_cast<uint32_t>(i),
          static_cast<uint32_t>(pick_jobs_.size()),
          0,
          s.drops + s.schedule.skipped,
          s.settings.fps,
          0};
    d.deferred_begin = d.deferred_end = static_cast<uint32_t>(deferred_.size());
    size_t bytes = 32;  // head and tail
    const bool budgeted = s.settings.max_kbps > 0;
    if (budgeted) candidates_.clear();
    for (world::CharacterId id : candidates) {
      const world::CharacterView v = world.view(id);
      if (v.type == nullptr || !wants(s.settings.interest, v)) continue;
      const size_t e = estimate(v, s.settings.format);
      if (budgeted) candidates_.push_back(candidate(s.settings, v, static_cast<uint32_t>(pick_jobs_.size()), e));
      pick_jobs_.push_back(Job{id, s.settings.format, fps, sees_own_pose(v, fps)});
      bytes += e;
    }
    d.end = static_cast<uint32_t>(pick_jobs_.size());
    s.schedule.characters = d.end - d.begin;
    const size_t n = d.end - d.begin;  // the interest (a budget sends fewer, but may send any of them)
    if (vertex_format(s.settings.format) && n > limits_.max_vertex_characters) {
      s.schedule.refused = true;
      sink.refuse(i, Refusal{Refusal::Kind::kTooManyVertexCharacters, n, bytes, s.settings.format});
      pick_jobs_.resize(d.begin);
      continue;
    }
    if (budgeted) {
      bytes = select_budgeted(world, s, d);
      if (d.end == d.begin && !candidates_.empty()) {  // nothing fits yet: no frame, the bucket fills
        s.budget.entries.swap(s.budget.proposed);      // (the accumulators go on)
        s.schedule.deferred -= candidates_.size();
        deferred_.resize(d.deferred_begin);
        continue;
      }
    }
    if (bytes > limits_.max_frame_bytes) {
      s.schedule.refused = true;
      sink.refuse(i, Refusal{Refusal::Kind::kFrameTooLarge, d.end - d.begin, bytes, s.settings.format});
      pick_jobs_.resize(d.begin);
      deferred_.resize(d.deferred_begin);
      continue;
    }
    due_.push_back(d);
    due_streams_.push_back(&s);
    demand_.push_back(bytes);
  }
  // Pass 2, the fair share (max-min over estimated bytes): when the due frames fit the tick's
  // budget every one is served; otherwise the level L with sum(min(demand, L)) = budget is found,
  // a frame within L is served, and a larger one's stream adds L to its deficit each due tick and
  // is served when the deficit covers the frame (so it gets about L bytes per tick, in whole frames).
  size_t total = 0;
  for (size_t b : demand_) total += b;
  double level = static_cast<double>(limits_.tick_bytes);
  if (total > limits_.tick_bytes) {
    order_.resize(demand_.size());
    for (size_t k = 0; k < order_.size(); ++k) order_[k] = static_cast<uint32_t>(k);
    std::sort(order_.begin(), order_.end(), [this](uint32_t a, uint32_t b) { return demand_[a] < demand_[b]; });
    double left = static_cast<double>(limits_.tick_bytes);
    for (size_t r = 0; r < order_.size(); ++r) {
      const double share = left / static_cast<double>(order_.size() - r);
      const double want = static_cast<double>(demand_[order_[r]]);
      if (want > share) {
        level = share;
        break;
      }
      left -= want;
    }
  }
  size_t kept = 0;
  for (size_t k = 0; k < due_.size(); ++k) {
    StreamDesc& s = *due_streams_[k];
    Due d = due_[k];
    const double want = static_cast<double>(demand_[k]);
    bool serve = true;
    if (want > level) {
      s.schedule.deficit += level;
      serve = s.schedule.deficit >= want;
      if (serve) s.schedule.deficit -= want;
    } else {
      s.schedule.deficit = 0.0;
    }
    // A skipped frame has taken its grid slot (grid.due above): the stream is next due on its next frame.
    if (!serve) {
      ++s.schedule.skipped;
      ++skipped_;
      continue;
    }
    if (d.budgeted) s.budget.entries.swap(s.budget.proposed);  // the accumulators as planned
    const uint32_t begin = static_cast<uint32_t>(picks_.size());
    for (uint32_t p = d.begin; p < d.end; ++p) {
      const Job& job = pick_jobs_[p];
      bool fresh = false;
      const uint32_t j = index_.find_or_insert(job, static_cast<uint32_t>(jobs_.size()), &fresh);
      if (fresh) jobs_.push_back(job);
      picks_.push_back(j);
    }
    d.begin = begin;
    d.end = static_cast<uint32_t>(picks_.size());
    due_[kept] = d;
    due_streams_[kept++] = &s;
  }
  due_.resize(kept);
  due_streams_.resize(kept);
}

void Publisher::build(const world::World& world, size_t k, int64_t sampled_unix_ns, Scratch& scratch, FrameSink& sink) {
  const Due& due = due_[k];
  StreamDesc& desc = *due_streams_[k];
  uint8_t* const base = bytes_->bytes_.data();
  // The head (fields 1-4) and the tail (field 6) around the records make the bytes protobuf would
  // give for the whole Frame: it writes fields in number order and skips zero values, and so do
  // these two partial Frames.
  guff::v1::Frame& head = scratch.head;
  head.set_tick(world.tick_count());
  head.set_server_time(world.time());
  head.set_sampled_unix_ns(sampled_unix_ns);
  head.set_drops(due.drops);
  const size_t head_size = head.ByteSizeLong();
  head.SerializeWithCachedSizesToArray(base + due.head);
  guff::v1::Frame& tail = scratch.tail;
  tail.set_fps(due.fps);
  tail.mutable_deferred_id_gaps()->Clear();  // (keeps its capacity)
  if (due.budgeted) {
    tail.mutable_deferred_id_gaps()->Add(deferred_.begin() + due.deferred_begin, deferred_.begin() + due.deferred_end);
    tail.set_max_kbps(desc.settings.max_kbps);
    const BudgetState& b = desc.budget;
    tail.set_budget_kbps(static_cast<float>(static_cast<double>(b.window_bytes) * 8.0 / 1000.0));
  } else {
    tail.set_max_kbps(0);
    tail.set_budget_kbps(0.0f);
  }
  const size_t tail_size = tail.ByteSizeLong();
  tail.SerializeWithCachedSizesToArray(base + due.head + head_size);
  ByteRange* const first = ranges_.data() + due.begin + 2 * k;
  ByteRange* r = first;
  *r = {due.head, head_size};
  size_t size = head_size + tail_size;
  double encode_ns = 0.0;
  for (uint32_t p = due.begin; p < due.end; ++p) {
    const uint32_t j = picks_[p];
    const uint32_t slot = pick_slot_[p];
    const size_t offset = slot == kNoSlot ? record_offset_[j] : pick_offset_[slot];
    const size_t length = slot == kNoSlot ? record_length_[j] : pick_length_[slot];
    size += length;
    encode_ns += static_cast<double>(job_ns_[j]) / static_cast<double>(sharers_[j]);
    if (r->offset + r->length == offset && r != first) {
      r->length += length;
    } else {
      *++r = {offset, length};
    }
  }
  *++r = {due.head + head_size, tail_size};
  desc.schedule.encode_ns += static_cast<uint64_t>(encode_ns);
  frame_bytes_[k] = size;
  if (size > limits_.max_frame_bytes) {  // the estimate let it through; the exact size does not
    desc.schedule.refused = true;
    refused_[k] = 1;
    sink.refuse(due.stream, Refusal{Refusal::Kind::kFrameTooLarge, due.end - due.begin, size, desc.settings.format});
    return;
  }
  refused_[k] = 0;
  if (due.budgeted) account_budgeted(world, k, size);
  ++desc.schedule.frames;
  desc.schedule.bytes += size;
  desc.schedule.character_frames += due.end - due.begin;
  WireFrame frame;
  frame.bytes = bytes_;
  frame.ranges = std::span<const ByteRange>(first, static_cast<size_t>(r - first) + 1);
  frame.size = size;
  frame.tick = world.tick_count();
  frame.characters = due.end - due.begin;
  frame.server_time = world.time();
  frame.sampled_unix_ns = sampled_unix_ns;
  frame.skipped = desc.schedule.skipped;
  sink.frame_ready(due.stream, frame);
}

PublishStats Publisher::publish(const world::World& world, std::span<StreamDesc> streams, int64_t sampled_unix_ns,
                                FrameSink& sink) {
  skipped_ = 0;
  plan(world, streams, sink);
  if (due_.empty()) return PublishStats{0, 0, 0, 0, skipped_};
  const size_t jobs = jobs_.size();
  if (encodings_.size() < jobs) encodings_.resize(jobs);
  for (std::vector<size_t>* v : {&record_offset_, &record_length_}) v->resize(jobs);
  job_ns_.resize(jobs);
  refill(sharers_, jobs, 0u);
  for (uint32_t j : picks_) ++sharers_[j];
  encodes_ += jobs;
  // Delta jobs' codes and state jobs' states, and a record slot for each pick of those streams.
  if (job_states_.size() < jobs) job_states_.resize(jobs);
  refill(job_state_ok_, jobs, uint8_t{0});
  job_code_offset_.resize(jobs);
  size_t codes = 0;
  for (size_t i = 0; i < jobs; ++i) {
    job_code_offset_[i] = static_cast<uint32_t>(codes);
    if (jobs_[i].format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA)
      codes += static_cast<size_t>(world.view(jobs_[i].id).type->num_joints());
  }
  if (job_codes_.size() < codes) job_codes_.resize(codes);
  refill(pick_slot_, picks_.size(), kNoSlot);
  delta_due_.clear();
  uint32_t slots = 0;
  for (size_t k = 0; k < due_.size(); ++k) {
    const PoseFormat f = due_streams_[k]->settings.format;
    if (f != guff::v1::POSE_JOINTS_QUANTIZED_DELTA && f != guff::v1::POSE_STATE) continue;
    delta_due_.push_back(static_cast<uint32_t>(k));
    for (uint32_t p = due_[k].begin; p < due_[k].end; ++p) pick_slot_[p] = slots++;
  }
  if (pick_frames_.size() < slots) {  // (a budget's frames vary in size: room to spare, made ready)
    const size_t warm = pick_frames_.size();
    pick_frames_.resize(slots + slots / 2);
    pick_spare_.resize(pick_frames_.size());
    for (size_t i = warm; i < pick_frames_.size(); ++i) {
      pick_frames_[i].mutable_position();
      reserve_record(*pick_frames_[i].mutable_pose());
    }
  }
  pick_offset_.resize(slots);
  pick_length_.resize(slots);
  refill(pick_key_, slots, uint8_t{0});
  struct Ctx {
    Publisher* self;
    const world::World* world;
    int64_t sampled;
    FrameSink* sink;
  } ctx{this, &world, sampled_unix_ns, &sink};
  // Encodings are dealt out by stride, not on demand: each thread's scratch then meets the same
  // kinds of job every tick, so once warm it never grows (a thread that first met a vertex job
  // late would allocate then).
  auto encode_strided = [](int thread, void* p) {
    auto* c = static_cast<Ctx*>(p);
    Publisher& self = *c->self;
    const size_t threads = self.scratch_.size();
    Scratch& scratch = self.scratch_[static_cast<size_t>(thread)];
    for (size_t i = static_cast<size_t>(thread); i < self.jobs_.size(); i += threads) {
      const int64_t t0 = now_ns();
      const bool delta = self.jobs_[i].format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
      const bool per_stream = delta || self.jobs_[i].format == guff::v1::POSE_STATE;
      const size_t n =
          delta ? self.types_.bind_local(self.types_.index_of(c->world->view(self.jobs_[i].id).type)).size() : 0;
      bool state_ok = false;
      self.encode(*c->world, self.jobs_[i], scratch, self.encodings_[i],
                  std::span<net::JointCode>(self.job_codes_.data() + self.job_code_offset_[i], n), &self.job_states_[i],
                  &state_ok);
      self.job_state_ok_[i] = state_ok ? 1 : 0;
      const size_t size = self.encodings_[i].ByteSizeLong();  // caches the sizes serialize uses
      // A delta or state job's encoding is never a record of its own: each stream makes its own from it.
      self.record_length_[i] = per_stream ? 0 : 1 + varint_size(size) + size;
      const uint64_t ns = static_cast<uint64_t>(now_ns() - t0);
      self.job_ns_[i] = ns;
      const size_t f = std::min<size_t>(static_cast<size_t>(self.jobs_[i].format), kPoseFormats - 1);
      scratch.encode_ns[f] += ns;
      ++scratch.encodings[f];
    }
  };
  auto serialize_strided = [](int thread, void* p) {
    Publisher& self = *static_cast<Ctx*>(p)->self;
    const size_t threads = self.scratch_.size();
    uint8_t* const base = self.bytes_->bytes_.data();
    for (size_t i = static_cast<size_t>(thread); i < self.jobs_.size(); i += threads) {
      if (self.record_length_[i] == 0) continue;
      const guff::v1::CharacterFrame& e = self.encodings_[i];
      uint8_t* out = base + self.record_offset_[i];
      *out++ = kCharactersTag;
      out = put_varint(static_cast<uint64_t>(e.GetCachedSize()), out);
      e.SerializeWithCachedSizesToArray(out);
    }
    for (size_t i = static_cast<size_t>(thread); i < self.pick_offset_.size(); i += threads) {
      const guff::v1::CharacterFrame& e = self.pick_frames_[i];
      uint8_t* out = base + self.pick_offset_[i];
      *out++ = kCharactersTag;
      out = put_varint(static_cast<uint64_t>(e.GetCachedSize()), out);
      e.SerializeWithCachedSizesToArray(out);
    }
  };
  auto delta_one = [](void* p, int task, int) {
    auto* c = static_cast<Ctx*>(p);
    c->self->encode_deltas(*c->world, c->self->delta_due_[static_cast<size_t>(task)]);
  };
  auto build_one = [](void* p, int task, int thread) {
    auto* c = static_cast<Ctx*>(p);
    Publisher& self = *c->self;
    self.build(*c->world, static_cast<size_t>(task), c->sampled, self.scratch_[static_cast<size_t>(thread)], *c->sink);
  };
  if (pool_ != nullptr && !jobs_.empty()) pool_->run_each(encode_strided, &ctx);
  if (pool_ == nullptr) encode_strided(0, &ctx);
  if (!delta_due_.empty()) {
    if (pool_ != nullptr) {
      pool_->run(static_cast<int>(delta_due_.size()), delta_one, &ctx);
    } else {
      for (size_t k = 0; k < delta_due_.size(); ++k) delta_one(&ctx, static_cast<int>(k), 0);
    }
  }
  // The layout: the records in job order (the first stream's picks, and every stream that picks
  // in the same order, are one range), then the delta streams' own records, then each frame's
  // head area.
  size_t offset = 0;
  for (size_t i = 0; i < jobs; ++i) {
    record_offset_[i] = offset;
    offset += record_length_[i];
  }
  for (size_t i = 0; i < pick_offset_.size(); ++i) {
    pick_offset_[i] = offset;
    offset += pick_length_[i];
  }
  bytes_ = bytes_pool_->acquire();
  std::vector<uint8_t>& bytes = bytes_->bytes_;
  for (Due& d : due_) {  // a budgeted frame's tail also lists its deferred ids (<= 5 bytes each)
    d.head = offset;
    d.area = kHeadArea + (d.budgeted ? 32 + 5 * size_t{d.deferred_end - d.deferred_begin} : 0);
    offset += d.area;
  }
  const size_t total = offset;
  if (bytes.size() < total) bytes.resize(std::max(total, bytes.size() + bytes.size() / 2));
  bytes_->size_ = total;
  ranges_.resize(picks_.size() + 2 * due_.size());
  frame_bytes_.resize(due_.size());
  refused_.resize(due_.size());
  // Any thread may build any frame: each thread's tail has room for a deferred list of the
  // largest budgeted interest (so a thread that meets a longer list does not allocate then).
  size_t longest = 0;
  for (const Due& d : due_)
    if (d.budgeted) longest = std::max<size_t>(longest, d.deferred_end - d.deferred_begin + d.end - d.begin);
  for (Scratch& sc : scratch_)
    if (static_cast<size_t>(sc.tail.deferred_id_gaps().Capacity()) < longest)
      sc.tail.mutable_deferred_id_gaps()->Reserve(static_cast<int>(longest + longest / 2));
  if (pool_ != nullptr && !jobs_.empty()) pool_->run_each(serialize_strided, &ctx);
  if (pool_ == nullptr) serialize_strided(0, &ctx);
  sink.begin(*bytes_);
  if (pool_ != nullptr) {
    pool_->run(static_cast<int>(due_.size()), build_one, &ctx);
  } else {
    for (size_t k = 0; k < due_.size(); ++k) build_one(&ctx, static_cast<int>(k), 0);
  }
  PublishStats stats{due_.size(), jobs, 0, 0, skipped_};
  for (size_t k = 0; k < due_.size(); ++k) {
    if (refused_[k]) continue;
    stats.character_frames += due_[k].end - due_[k].begin;
    stats.bytes += frame_bytes_[k];
  }
  bytes_->unref();  // the sink holds its own references
  bytes_ = nullptr;
  return stats;
}

}  // namespace guff::server
