#pragma once
// The character types guffd serves: the built-in soldier (config::sample_character_type) and
// the --types files (config::load_character_type), registered in the World, and what clients
// learn of them (ListTypes: names, skeletons, bind poses, states, sequences; frames name a type
// by its index here; GetTypeAssets: each type's geometry and linear-blend skin, type_assets.h).
//
// Built once at start on the io thread; immutable afterwards, so readable from any thread.

#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/v1/guff.pb.h"
#include "guff/world/world.h"

namespace guff::server {

class TypeCatalogue {
 public:
  // Registers the soldier, then each file's type, in `world`; fails on the first file that does
  // not load or whose name is taken (the error names the file).
  Result<bool> load(world::World& world, const std::vector<std::string>& type_files);
  // Describes every type registered in `world` (after load; also usable alone, e.g. in tests),
  // building each one's assets (the costly part; assets_build_ms says how long each took).
  void describe(const world::World& world);

  const guff::v1::ListTypesReply& list_types() const { return reply_; }
  // The index frames carry for `type` (a type of the described world).
  uint32_t index_of(const world::CharacterType* type) const { return index_.at(type); }
  // The bind pose of the type at `index` (the quantized joint codec's reference).
  std::span<const Transform> bind_local(uint32_t index) const { return bind_local_[index]; }
  // The translation step of POSE_JOINTS_QUANTIZED_DELTA for the type at `index`
  // (net::joints_delta_step of its bind pose's and clips' largest translation component).
  float delta_step(uint32_t index) const { return delta_step_[index]; }
  // GetTypeAssets's reply for the type called `name`, or null; with `clips`, the reply that also
  // carries the type's clips payload (and its own content hash).
  const guff::v1::TypeAssets* assets(std::string_view name, bool clips = false) const;
  // The type names, in ListTypes order (for did-you-mean hints).
  std::vector<std::string_view> names() const;
  // Per type (ListTypes order): the serialized size of its assets and how long building them took.
  size_t assets_bytes(uint32_t index) const { return assets_[index].ByteSizeLong(); }
  double assets_build_ms(uint32_t index) const { return assets_ms_[index]; }

 private:
  guff::v1::ListTypesReply reply_;
  std::unordered_map<const world::CharacterType*, uint32_t> index_;
  std::vector<std::vector<Transform>> bind_local_;
  std::vector<float> delta_step_;
  std::vector<guff::v1::TypeAssets> assets_;      // ListTypes order
  std::vector<guff::v1::TypeAssets> with_clips_;  // the same with the clips payload (ListTypes order)
  std::vector<double> assets_ms_;
};

}  // namespace guff::server
