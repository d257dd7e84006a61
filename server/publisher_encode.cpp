// The publisher's encode phase (publisher.h, phase 2): one shared encoding per job, and the delta
// and state streams' own records against their acknowledged baselines.
#include <algorithm>

#include "guff/playback/timing.h"
#include "guff/rig/mesh.h"
#include "guff/wire/anim_state_codec.h"
#include "guff/wire/header_codec.h"
#include "guff/wire/joints_delta_codec.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/anim_state.h"
#include "publisher.h"
#include "publisher_internal.h"
#include "server_limits.h"

namespace guff::server {

using namespace detail;  // publisher_internal.h

using guff::v1::PoseFormat;

void Publisher::encode(const world::World& world, const Job& job, Scratch& scratch, guff::v1::CharacterFrame& out,
                       std::span<net::JointCode> codes, world::AnimState* state, bool* state_ok) const {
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
  // A job index meets characters and formats in any mix from tick to tick (a budget's picks
  // vary): every encoding's pose has room for the largest of its format made so far, and half again.
  std::atomic<size_t>& high_encoding = high_encoding_[std::min<size_t>(static_cast<size_t>(format), kPoseFormats - 1)];
  if (const size_t high = high_encoding.load(std::memory_order_relaxed); pose->capacity() < high)
    pose->reserve(high + high / 2);
  switch (format) {
    case guff::v1::POSE_LOCAL_F32: net::encode_joints_f32(local, *pose); break;
    case guff::v1::POSE_MODEL_F32: net::encode_joints_f32(model, *pose); break;
    case guff::v1::POSE_JOINTS_QUANTIZED: net::encode_joints_quantized(local, types_.bind_local(type), *pose); break;
    // The codes only, shared by every delta stream; each stream's record is made against its own
    // baseline (encode_deltas).
    case guff::v1::POSE_JOINTS_QUANTIZED_DELTA:
      net::quantize_joints(local, types_.bind_local(type), types_.delta_step(type), codes);
      break;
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
    case guff::v1::POSE_STATE:
      // The animation state as this observer sees it (its `back` on the stream's grid): the
      // client's sample_local_pose of it is this stream's POSE_LOCAL_F32 pose bit for bit. Kept
      // for the streams' own records (encode_deltas: absolute, or deltas against what they hold).
      *state_ok = world.anim_state(v.id, job.own_pose ? 0.0 : job.fps, *state);
      break;
    default: break;
  }
  size_t high = high_encoding.load(std::memory_order_relaxed);
  while (pose->size() > high && !high_encoding.compare_exchange_weak(high, pose->size(), std::memory_order_relaxed)) {
  }
}

// Any stream's records may land in any pick slot: each slot's pose gets room for the largest
// record made so far (and half again), so that once warm a key in a slot that held deltas does
// not allocate.
void Publisher::reserve_record(std::string& pose) const {
  const size_t high = high_record_.load(std::memory_order_relaxed);
  if (pose.capacity() < high) pose.reserve(high + high / 2);
}

void Publisher::note_record(size_t size) {
  size_t high = high_record_.load(std::memory_order_relaxed);
  while (size > high && !high_record_.compare_exchange_weak(high, size, std::memory_order_relaxed)) {
  }
}

void Publisher::encode_deltas(const world::World& world, size_t k) {
  const Due& due = due_[k];
  StreamDesc& desc = *due_streams_[k];
  DeltaHistory& h = desc.delta;
  const int64_t t0 = now_ns();
  const uint64_t tick = world.tick_count();
  if (desc.missing_baselines != h.missing_seen) {  // the client lacks a baseline: forget them all
    h.missing_seen = desc.missing_baselines;
    h.sent.clear();
    h.states.clear();
    h.headers.clear();
  }
  // Compact headers: the newest frame the client holds, as for the joints' deltas, but for both
  // formats: the SDK and the viewer restore headers on their library thread, every frame in order,
  // before any queue (decodes_every_frame), so a POSE_STATE stream's headers need not wait for the
  // application's acknowledgements.
  const bool compact = desc.settings.compact_header;
  if (compact) {
    h.headers.mark_held(desc.ack_tick);
    if (desc.settings.decodes_every_frame) h.headers.mark_held(desc.written_tick);
    h.headers.begin_frame(tick);
  }
  // The frames the client holds: each one it acknowledged, and (a client that decodes every frame
  // in order) each one the transport started writing, which it decodes before any later one,
  // however late its acknowledgements are. (Not for POSE_STATE, which the application samples
  // after the subscription's queue, which may drop.) Each character's baseline is its newest
  // record in those frames, so a character a budget left out of the last frames still gets a delta.
  const bool joints = desc.settings.format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
  h.sent.mark_held(desc.ack_tick);
  h.states.mark_held(desc.ack_tick);
  if (desc.settings.decodes_every_frame && joints) h.sent.mark_held(desc.written_tick);
  if (!joints) {
    const uint64_t oldest = tick > net::kMaxDeltaTicks ? tick - net::kMaxDeltaTicks : 1;
    h.states.begin_frame(tick);
    world::AnimState baseline;
    for (uint32_t p = due.begin; p < due.end; ++p) {
      const uint32_t j = picks_[p];
      const uint32_t slot = pick_slot_[p];
      guff::v1::CharacterFrame& rec = pick_frames_[slot];
      if (!rec.has_position() && pick_spare_[slot])
        rec.unsafe_arena_set_allocated_position(pick_spare_[slot].release());
      copy_character_frame(encodings_[j], rec);  // every field; the shared encoding's pose is empty
      uint64_t base = 0;
      if (job_state_ok_[j]) {  // (else a character the World does not know: an empty pose)
        const world::AnimState& state = job_states_[j];
        const auto& seqs = world.view(rec.id()).type->sequences();
        std::string* pose = rec.mutable_pose();
        reserve_record(*pose);
        if (h.states.find_held(rec.id(), oldest, baseline, &base) &&
            net::encode_anim_state_delta(seqs, state, baseline, static_cast<uint32_t>(tick - base), *pose)) {
          ++h.deltas;
        } else {
          net::encode_anim_state(seqs, state, *pose);
          ++h.keys;
          pick_key_[slot] = 1;
        }
        h.states.add(rec.id(), state);  // beyond the history's bound: absolute next time
        note_record(pose->size());
      }
      if (compact) compact_header(h, rec, slot, tick);
      const size_t size = rec.ByteSizeLong();
      pick_length_[pick_slot_[p]] = 1 + varint_size(size) + size;
    }
    h.states.commit();
    if (compact) h.headers.commit();
    desc.schedule.encode_ns += static_cast<uint64_t>(now_ns() - t0);
    return;
  }
  const uint64_t oldest = tick > net::kMaxJointsDeltaTicks ? tick - net::kMaxJointsDeltaTicks : 1;
  h.sent.begin_frame(tick);
  for (uint32_t p = due.begin; p < due.end; ++p) {
    const uint32_t j = picks_[p];
    const uint32_t slot = pick_slot_[p];
    guff::v1::CharacterFrame& rec = pick_frames_[slot];
    if (!rec.has_position() && pick_spare_[slot]) rec.unsafe_arena_set_allocated_position(pick_spare_[slot].release());
    copy_character_frame(encodings_[j], rec);  // every field; the shared encoding's pose is empty
    const uint32_t type = rec.type_index();
    const std::span<const net::JointCode> codes(job_codes_.data() + job_code_offset_[j],
                                                types_.bind_local(type).size());
    const float step = types_.delta_step(type);
    net::JointsHistory::Found b;
    std::string* pose = rec.mutable_pose();
    reserve_record(*pose);
    uint64_t base = 0;
    if (h.sent.find_held(rec.id(), oldest, b, &base) && b.codes.size() == codes.size() && b.step == step) {
      net::encode_joints_delta(codes, b.codes, step, static_cast<uint32_t>(tick - base), *pose);
      ++h.deltas;
    } else {
      net::encode_joints_key(codes, step, *pose);
      ++h.keys;
      pick_key_[slot] = 1;
    }
    h.sent.add(rec.id(), codes, step);  // beyond the history's bound: a key next time
    note_record(pose->size());
    if (compact) compact_header(h, rec, slot, tick);
    const size_t size = rec.ByteSizeLong();
    pick_length_[pick_slot_[p]] = 1 + varint_size(size) + size;
  }
  h.sent.commit();
  if (compact) h.headers.commit();
  desc.schedule.encode_ns += static_cast<uint64_t>(now_ns() - t0);
}

void Publisher::compact_header(DeltaHistory& h, guff::v1::CharacterFrame& rec, uint32_t slot, uint64_t tick) {
  const net::CharacterHeader header = net::header_of(rec);
  const uint64_t oldest = tick > net::kMaxDeltaTicks ? tick - net::kMaxDeltaTicks : 1;
  uint64_t base = 0;
  const net::HeaderBaseline* b = h.headers.find_held(rec.id(), oldest, &base);
  std::string* out = rec.mutable_header();
  out->clear();
  net::HeaderBaseline next;
  net::encode_header(header, b, b != nullptr ? static_cast<uint32_t>(tick - base) : 0, *out, next);
  h.headers.add(rec.id(), next);  // beyond the history's bound: absolute next time
  net::clear_header_fields(rec);
  if (rec.has_position()) {  // kept for the slot's next full record (protobuf would free it)
    if (pick_spare_[slot]) rec.clear_position();
    else pick_spare_[slot].reset(rec.unsafe_arena_release_position());
  }
}

}  // namespace guff::server
