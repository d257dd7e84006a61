#include "publisher.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "guff/playback/timing.h"
#include "guff/rig/mesh.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/anim_state.h"

namespace guff::server {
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

bool joint_format(PoseFormat f) {
  return f == guff::v1::POSE_LOCAL_F32 || f == guff::v1::POSE_MODEL_F32 || f == guff::v1::POSE_JOINTS_QUANTIZED;
}

void set_vec(guff::v1::Vec3* out, const Vec3& v) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

uint64_t mix(uint64_t x) {  // splitmix64's finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

// ---- FrameBuffer -------------------------------------------------------------------------------
FrameBuffer::~FrameBuffer() {
  for (guff::v1::CharacterFrame* c : spare) delete c;
}

void FrameBuffer::resize(int n) {
  auto* characters = frame.mutable_characters();
  while (characters->size() > n) spare.push_back(characters->ReleaseLast());
  while (characters->size() < n) {
    if (spare.empty()) {
      characters->Add();
    } else {
      characters->AddAllocated(spare.back());
      spare.pop_back();
    }
  }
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
}

// ---- JobIndex ------------------------------------------------------------------------------------
void Publisher::JobIndex::clear() {
  count_ = 0;
  if (++stamp_ == 0) {  // wrapped: forget every old stamp once
    for (Slot& s : slots_) s.stamp = 0;
    stamp_ = 1;
  }
}

uint32_t Publisher::JobIndex::find_or_insert(const Job& job, uint32_t next, bool* fresh) {
  if ((count_ + 1) * 2 > slots_.size()) grow();
  const double fps = job.own_pose ? 0.0 : job.fps;  // every rate that sees the tick's pose shares it
  const int32_t format = static_cast<int32_t>(job.format);
  const uint64_t h = mix((static_cast<uint64_t>(job.id) << 8) ^ static_cast<uint64_t>(format) ^
                         (std::bit_cast<uint64_t>(fps) * 0x9e3779b97f4a7c15ull));
  const size_t mask = slots_.size() - 1;
  for (size_t i = static_cast<size_t>(h) & mask;; i = (i + 1) & mask) {
    Slot& s = slots_[i];
    if (s.stamp != stamp_) {
      s = Slot{job.id, format, fps, next, stamp_};
      ++count_;
      *fresh = true;
      return next;
    }
    if (s.id == job.id && s.format == format && s.fps == fps) {
      *fresh = false;
      return s.value;
    }
  }
}

void Publisher::JobIndex::grow() {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(std::max<size_t>(64, old.size() * 2), Slot{0, 0, 0.0, 0, 0});
  const uint32_t live = stamp_;
  count_ = 0;
  for (const Slot& s : old) {
    if (s.stamp != live) continue;
    bool fresh = false;
    const Job job{s.id, static_cast<PoseFormat>(s.format), s.fps, s.fps == 0.0};
    find_or_insert(job, s.value, &fresh);
  }
}

// ---- Publisher -----------------------------------------------------------------------------------
Publisher::Publisher(const TypeCatalogue& types, double tick_rate, ThreadPool* pool)
    : types_(types), tick_rate_(tick_rate), pool_(pool), scratch_(static_cast<size_t>(pool ? pool->size() : 1)) {}

void Publisher::plan(const world::World& world, std::span<StreamDesc> streams) {
  jobs_.clear();
  picks_.clear();
  due_.clear();
  index_.clear();
  // The streams' grids are over the world clock counted in ticks: a stream at `fps` observes it
  // as a character at fps observes its fps_ref clock (playback/timing.h).
  const double ticks = world.time() * tick_rate_;
  bool listed = false;
  for (size_t i = 0; i < streams.size(); ++i) {
    StreamDesc& s = streams[i];
    const double fps = s.settings.fps;
    if (fps <= 0.0) continue;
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
    Due d{static_cast<uint32_t>(i), static_cast<uint32_t>(picks_.size()), 0, s.drops, s.settings.fps};
    for (world::CharacterId id : candidates) {
      const world::CharacterView v = world.view(id);
      if (v.type == nullptr || !wants(s.settings.interest, v)) continue;
      const Job job{id, s.settings.format, fps, sees_own_pose(v, fps)};
      bool fresh = false;
      const uint32_t k = index_.find_or_insert(job, static_cast<uint32_t>(jobs_.size()), &fresh);
      if (fresh) jobs_.push_back(job);
      picks_.push_back(k);
    }
    d.end = static_cast<uint32_t>(picks_.size());
    due_.push_back(d);
  }
}

void Publisher::encode(const world::World& world, const Job& job, Scratch& scratch,
                       guff::v1::CharacterFrame& out) const {
  const world::CharacterView v = world.view(job.id);
  const PoseFormat format = job.format;
  // Every field is set below; no Clear(), which would free the position (the message is reused).
  out.mutable_pose()->clear();
  const uint32_t type = types_.index_of(v.type);
  out.set_id(v.id);
  out.set_type_index(type);
  out.set_state_index(static_cast<uint32_t>(std::max(0, v.type->fsm().find_state(v.state))));
  out.set_sequence_index(static_cast<uint32_t>(std::max(0, v.type->find_sequence(v.sequence))));
  out.set_following_index(v.following.empty() ? -1 : v.type->find_sequence(v.following));
  out.set_blend_weight(v.blend_weight);
  set_vec(out.mutable_position(), v.world.translation);
  out.set_heading(net::heading_of(v.world.rotation));
  out.set_format(format);
  std::span<const Transform> local = v.local, model = v.model;
  double clock = job.own_pose ? v.clock : playback::ObserverClock(job.fps, v.type->fps_ref()).quantise(v.clock);
  if (!job.own_pose && joint_format(format)) {
    const size_t joints = static_cast<size_t>(v.type->num_joints());
    scratch.local.resize(joints);
    scratch.model.resize(joints);
    world::ObservedInfo info;
    if (world.sample_observed(v.id, job.fps, scratch.observe, scratch.local, scratch.model, &info)) {
      local = scratch.local;
      model = scratch.model;
      clock = info.clock;
    }
  }
  out.set_clock(clock);
  out.set_frame(std::max(0.0, v.frame - (v.clock - clock)));
  std::string* pose = out.mutable_pose();
  switch (format) {
    case guff::v1::POSE_LOCAL_F32: net::encode_joints_f32(local, *pose); break;
    case guff::v1::POSE_MODEL_F32: net::encode_joints_f32(model, *pose); break;
    case guff::v1::POSE_JOINTS_QUANTIZED: net::encode_joints_quantized(local, types_.bind_local(type), *pose); break;
    case guff::v1::POSE_VERTICES_F32:
    case guff::v1::POSE_VERTICES_Q16: {
      // World::skin honours a transition's per-vertex cross-fade (both sides skinned, lerped)
      // and samples the observer's clock itself.
      const Mesh* mesh = v.type->mesh();
      if (mesh == nullptr) break;
      scratch.vertices.resize(static_cast<size_t>(mesh->num_vertices()));
      if (!world.skin(v.id, job.own_pose ? 0.0 : job.fps, scratch.vertices, scratch.skin)) break;
      if (format == guff::v1::POSE_VERTICES_F32) net::encode_vertices_f32(scratch.vertices, *pose);
      else net::encode_vertices_q16(scratch.vertices, *pose);
      break;
    }
    case guff::v1::POSE_STATE: {
      // The animation state as this observer sees it (its `back` on the stream's grid): the
      // client's sample_local_pose of it is this stream's POSE_LOCAL_F32 pose bit for bit.
      // Absolute records: without acknowledgements there is no baseline the client is known to hold.
      world::AnimState state;
      if (world.anim_state(v.id, job.own_pose ? 0.0 : job.fps, state))
        net::encode_anim_state(v.type->sequences(), state, *pose);
      break;
    }
    default: break;
  }
}

void Publisher::build(const world::World& world, const Due& due, int64_t sampled_unix_ns, FrameSink& sink) const {
  FrameBuffer* buffer = sink.frame_for(due.stream);
  if (buffer == nullptr) return;
  // The sink's buffers are reused: copying this tick's encodings in allocates only when a frame
  // outgrows every earlier one of that buffer.
  guff::v1::Frame& frame = buffer->frame;
  frame.set_tick(world.tick_count());
  frame.set_server_time(world.time());
  frame.set_sampled_unix_ns(sampled_unix_ns);
  frame.set_drops(due.drops);
  frame.set_fps(due.fps);
  buffer->resize(static_cast<int>(due.end - due.begin));
  auto* characters = frame.mutable_characters();
  for (uint32_t p = due.begin; p < due.end; ++p)
    copy_character_frame(encodings_[picks_[p]], *characters->Mutable(static_cast<int>(p - due.begin)));
  sink.frame_ready(due.stream, buffer);
}

PublishStats Publisher::publish(const world::World& world, std::span<StreamDesc> streams, int64_t sampled_unix_ns,
                                FrameSink& sink) {
  plan(world, streams);
  if (due_.empty()) return {};
  if (encodings_.size() < jobs_.size()) encodings_.resize(jobs_.size());
  encodes_ += jobs_.size();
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
    const size_t threads = c->self->scratch_.size();
    Scratch& scratch = c->self->scratch_[static_cast<size_t>(thread)];
    for (size_t i = static_cast<size_t>(thread); i < c->self->jobs_.size(); i += threads)
      c->self->encode(*c->world, c->self->jobs_[i], scratch, c->self->encodings_[i]);
  };
  auto build_one = [](void* p, int task, int) {
    auto* c = static_cast<Ctx*>(p);
    c->self->build(*c->world, c->self->due_[static_cast<size_t>(task)], c->sampled, *c->sink);
  };
  if (pool_ != nullptr) {
    if (!jobs_.empty()) pool_->run_each(encode_strided, &ctx);
    pool_->run(static_cast<int>(due_.size()), build_one, &ctx);
  } else {
    encode_strided(0, &ctx);
    for (size_t k = 0; k < due_.size(); ++k) build_one(&ctx, static_cast<int>(k), 0);
  }
  return {due_.size(), jobs_.size()};
}

}  // namespace guff::server
