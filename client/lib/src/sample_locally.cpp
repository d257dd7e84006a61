// guff::client "sample locally" (guff/client/sample_locally.h).
#include "guff/client/sample_locally.h"

#include <algorithm>
#include <iterator>

#include "guff/client/pose.h"
#include "guff/wire/anim_clips_codec.h"

namespace guff::client {

Result<std::shared_ptr<const Skeleton>> skeleton_of(const TypeInfo& type) {
  md5::MeshFile mesh;
  mesh.joints.resize(type.num_joints());
  for (size_t j = 0; j < type.num_joints(); ++j) {
    md5::MeshJoint& joint = mesh.joints[j];
    joint.name = j < type.joint_names.size() ? type.joint_names[j] : std::string();
    joint.parent = type.parents[j];
    if (j < type.bind_model.size()) {
      joint.position = type.bind_model[j].translation;
      joint.orientation = md5_from_quat(type.bind_model[j].rotation);
    }
  }
  return Skeleton::build(mesh, type.name);
}

LocalSampler::LocalSampler(size_t history) : history_(history < 1 ? 1 : history) {}

Result<bool> LocalSampler::add_type(const TypeInfo& info, std::string_view clips_payload) {
  auto skeleton = skeleton_of(info);
  if (!skeleton) return skeleton.error();
  auto built = net::decode_type_clips(clips_payload, *skeleton);
  if (!built) return built.error();
  if ((*built)->name() != info.name)
    return Error{info.name, 0, 0, "the clips payload is type \"" + (*built)->name() + "\"'s"};
  Type t;
  t.type = *built;
  t.hash = net::stored_type_clips_hash(clips_payload);
  t.parents = info.parents;
  t.inverse_bind = info.inverse_bind;
  types_[info.index] = std::move(t);
  for (auto it = characters_.begin(); it != characters_.end();)
    it = it->second.type_index == info.index ? characters_.erase(it) : std::next(it);
  ok_ = false;
  last_ = nullptr;
  last_type_ = nullptr;
  return true;
}

const world::CharacterType* LocalSampler::type(uint32_t type_index) const {
  const auto it = types_.find(type_index);
  return it == types_.end() ? nullptr : it->second.type.get();
}

uint64_t LocalSampler::clips_hash(uint32_t type_index) const {
  const auto it = types_.find(type_index);
  return it == types_.end() ? 0 : it->second.hash;
}

net::StateDecode LocalSampler::receive(uint32_t type_index, uint32_t character, uint64_t tick,
                                       std::string_view record) {
  ok_ = false;
  last_ = nullptr;
  const auto t = types_.find(type_index);
  if (t == types_.end()) return net::StateDecode::kInvalid;
  const world::CharacterType& type = *t->second.type;
  net::AnimStateHeader h;
  if (!net::read_anim_state_header(record, h)) return net::StateDecode::kMalformed;
  Character& c = characters_[character];
  if (c.ring.empty() || c.type_index != type_index) {
    c.type_index = type_index;
    c.ring.assign(history_ + 1, Received{});
  }
  const Received* base = nullptr;
  if (h.delta) {
    for (const Received& r : c.ring)
      if (r.used && tick >= h.ticks && r.tick == tick - h.ticks) base = &r;
    if (base == nullptr) return net::StateDecode::kNoBaseline;
  }
  // The slot to write: this tick's (a repeat), else a free one, else the oldest; never the baseline.
  Received* slot = nullptr;
  for (Received& r : c.ring) {
    if (&r == base) continue;
    if (r.used && r.tick == tick) {
      slot = &r;
      break;
    }
    if (slot == nullptr || (slot->used && (!r.used || r.tick < slot->tick))) slot = &r;
  }
  const size_t joints = size_t(type.num_joints());
  net::StateDecode status =
      net::decode_anim_state(record, type.sequences(), base ? &base->state : nullptr, slot->state, slot->pose);
  if (status == net::StateDecode::kBadBuffer) {
    slot->pose.resize(joints);  // the first frozen pose this slot holds
    status = net::decode_anim_state(record, type.sequences(), base ? &base->state : nullptr, slot->state, slot->pose);
  }
  if (status != net::StateDecode::kOk) return status;
  slot->tick = tick;
  slot->used = true;
  local_.resize(joints);
  if (!world::sample_local_pose(type, slot->state, local_, scratch_)) {
    slot->used = false;
    return net::StateDecode::kInvalid;
  }
  last_type_ = &t->second;
  last_ = slot;
  ok_ = true;
  return net::StateDecode::kOk;
}

std::span<const Transform> LocalSampler::model() {
  if (!ok_) return {};
  model_.resize(local_.size());
  if (!local_to_model(last_type_->parents, local_, model_)) return {};
  return model_;
}

std::span<const Mat3x4> LocalSampler::palette_3x4() {
  const auto m = model();
  palette_3x4_.resize(m.size());
  if (m.empty() || !skinning_palette(m, last_type_->inverse_bind, palette_3x4_)) return {};
  return palette_3x4_;
}

std::span<const Mat4> LocalSampler::palette_4x4() {
  const auto m = model();
  palette_4x4_.resize(m.size());
  if (m.empty() || !skinning_palette(m, last_type_->inverse_bind, palette_4x4_)) return {};
  return palette_4x4_;
}

void LocalSampler::forget(uint32_t character) {
  characters_.erase(character);
  ok_ = false;  // the last receive's state may have been this character's
  last_ = nullptr;
}

uint64_t LocalSampler::newest_tick(uint32_t character) const {
  const auto it = characters_.find(character);
  uint64_t newest = 0;
  if (it != characters_.end())
    for (const Received& r : it->second.ring)
      if (r.used) newest = std::max(newest, r.tick);
  return newest;
}

}  // namespace guff::client
