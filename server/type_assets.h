#pragma once
// GetTypeAssets's reply for one character type: its mesh sections' bind-pose geometry and the
// skin converted to linear-blend form (guff/rig/linear_skin.h), packed little-endian, with the
// conversion's measured error and the content hash (docs/wire-format.md "Type assets").
//
// Built once per type at start (TypeCatalogue), on the io thread; the messages are immutable
// afterwards. Pure functions otherwise: callable from any thread.

#include <cstdint>
#include <string>

#include "guff/v1/guff.pb.h"
#include "guff/world/character_type.h"

namespace guff::server {

// The assets of `type`: content_hash set, unchanged false. A type without a mesh has no sections
// (error 0, "no mesh"). Measures the conversion error over the bind pose and every keyframe of
// every distinct clip of the type's sequences (the costly part: 22-35 ms measured for the soldier).
guff::v1::TypeAssets build_type_assets(const world::CharacterType& type);

// `assets` with the type's clips payload (guff/wire/anim_clips_codec.h; GetTypeAssets with clips)
// and the content hash of that reply. When the payload cannot reproduce the type's clips exactly
// (encode_type_clips refuses) the reply carries no clips: a client asking for them gets none
// rather than clips that would sample differently.
guff::v1::TypeAssets with_type_clips(const guff::v1::TypeAssets& assets, const world::CharacterType& type);

}  // namespace guff::server
