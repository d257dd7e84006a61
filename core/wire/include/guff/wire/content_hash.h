#pragma once
// The content hash of a GetTypeAssets reply (docs/wire-format.md "Content hash"): FNV-1a 64 of the
// reply's canonical byte stream. One implementation for the server, which sets content_hash, and the
// client SDK, which checks it.

#include <cstdint>

#include "guff/v1/guff.pb.h"

namespace guff::wire {

// FNV-1a 64 of every field but content_hash and unchanged, in the order the specification gives
// (clips, row 8, only when the reply carries them).
uint64_t type_assets_hash(const guff::v1::TypeAssets& reply);

}  // namespace guff::wire
