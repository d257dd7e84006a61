#include "type_catalogue.h"

#include <chrono>

#include "guff/config/character_type.h"
#include "guff/rig/mesh.h"
#include "guff/rig/skeleton.h"
#include "guff/sample/soldier.h"
#include "guff/wire/joints_delta_codec.h"
#include "type_assets.h"

namespace guff::server {

Result<bool> TypeCatalogue::load(world::World& world, const std::vector<std::string>& type_files) {
  auto soldier = config::sample_character_type(sample::make_soldier());
  if (!soldier.ok()) return soldier.error();
  auto added = world.add_type(*soldier);
  if (!added.ok()) return added.error();
  for (const std::string& path : type_files) {
    auto type = config::load_character_type(path);
    if (!type.ok()) return type.error();
    auto ok = world.add_type(*type);
    if (!ok.ok()) return Error{path, 0, 0, ok.error().message + " (type \"" + (*type)->name() + "\")"};
  }
  describe(world);
  return true;
}

void TypeCatalogue::describe(const world::World& world) {
  reply_.Clear();
  index_.clear();
  bind_local_.clear();
  delta_step_.clear();
  assets_.clear();
  with_clips_.clear();
  assets_ms_.clear();
  for (const auto& type : world.types()) {
    const uint32_t index = static_cast<uint32_t>(reply_.types_size());
    index_[type.get()] = index;
    guff::v1::CharacterTypeInfo* info = reply_.add_types();
    info->set_name(type->name());
    info->set_fps_ref(type->fps_ref());
    const Skeleton& sk = type->skeleton();
    for (int j = 0; j < sk.num_joints(); ++j) {
      info->add_joint_names(sk.names()[static_cast<size_t>(j)]);
      info->add_parents(sk.parents()[static_cast<size_t>(j)]);
      const Transform& b = sk.bind_local()[static_cast<size_t>(j)];
      for (float f :
           {b.translation.x, b.translation.y, b.translation.z, b.rotation.x, b.rotation.y, b.rotation.z, b.rotation.w})
        info->add_bind_local(f);
    }
    bind_local_.emplace_back(sk.bind_local().begin(), sk.bind_local().end());
    // The delta format's translation grid: its range covers the bind pose and every clip key
    // (blends lie between keys), so every pose's error is that range / 65535.
    float range = net::largest_translation(sk.bind_local());
    for (const playback::Sequence& seq : type->sequences())
      for (int f = 0; f < seq.clip().num_frames(); ++f) range = net::largest_translation(seq.clip().keyframe(f), range);
    delta_step_.push_back(net::joints_delta_step(range));
    for (const behaviour::StateDef& s : type->fsm().states()) info->add_states(s.name);
    for (const playback::Sequence& s : type->sequences()) info->add_sequences(s.name());
    for (const std::string& e : type->fsm().events()) info->add_events(e);
    info->set_num_vertices(type->mesh() ? static_cast<uint32_t>(type->mesh()->num_vertices()) : 0u);
    const auto t0 = std::chrono::steady_clock::now();
    assets_.push_back(build_type_assets(*type));
    assets_ms_.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    with_clips_.push_back(with_type_clips(assets_.back(), *type));
  }
}

const guff::v1::TypeAssets* TypeCatalogue::assets(std::string_view name, bool clips) const {
  for (size_t i = 0; i < assets_.size(); ++i)
    if (assets_[i].type() == name) return clips ? &with_clips_[i] : &assets_[i];
  return nullptr;
}

std::vector<std::string_view> TypeCatalogue::names() const {
  std::vector<std::string_view> out;
  for (const guff::v1::CharacterTypeInfo& t : reply_.types()) out.push_back(t.name());
  return out;
}

}  // namespace guff::server
