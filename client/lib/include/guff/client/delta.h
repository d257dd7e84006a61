#pragma once
// guff::client::DeltaResolver — POSE_JOINTS_QUANTIZED_DELTA on the receiving side (docs/sdk.md
// "Delta streams", docs/wire-format.md "POSE_JOINTS_QUANTIZED_DELTA"). The server sends each
// character as a key or as a delta against a frame the client acknowledged; the resolver keeps the
// codes of the last frames it resolved and rewrites every record of a frame, in place, as a key of
// the same codes (decoding a delta gives exactly a key's codes), so that PoseDecoder, decode_local
// and everything after them see self-contained records. Then the client acknowledges the frame.
//
// A Subscription does all of this itself (it resolves each frame on its thread before handing it
// over and sends the acknowledgement); use a resolver directly only with a Stream of your own.
// Frames must be resolved in the order they arrive, every one of them (a frame skipped is simply
// never a baseline). A record whose baseline is not held (a reconnect, a history too short)
// stays a delta — PoseDecoder says kNeedsBaseline for it — and the result says to report
// missing_baseline, after which the server sends keys.
//
// Compact headers (ClientReport.compact_header, docs/wire-format.md "Compact header"), in any
// format: the resolver decodes each character's `header` against the header it kept of the frame
// the record names, restores the full fields (type, state, sequence, frame, clock, position,
// heading, format, following, blend weight) and clears `header`, first, before the poses. A header
// whose baseline is not held is left as it is (the character shows POSE_NONE and a non-empty
// `header`: skip it) and counts as unresolved.
//
// Allocation: none once warm (the history's storage and the records' strings are reused; a
// compact frame's positions come from a pool that recycle() refills from a frame about to be
// read into).
// Not synchronised: one resolver per stream, on the thread that reads it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "guff/v1/guff.pb.h"
#include "guff/wire/header_history.h"
#include "guff/wire/joints_history.h"

namespace guff::client {

struct DeltaResolution {
  size_t keys = 0;                // records that arrived as keys
  size_t deltas = 0;              // records resolved against a baseline
  size_t unresolved = 0;          // records whose baseline is not held (left as they are)
  size_t malformed = 0;           // records that do not decode (left as they are)
  size_t headers = 0;             // compact headers restored (counted in none of the above)
  size_t unresolved_headers = 0;  // compact headers whose baseline is not held, or malformed
  // What to send: ClientReport.ack_tick = ack_tick (when non-zero: a frame with delta records),
  // missing_baseline = missing (a record or header whose baseline is not held).
  uint64_t ack_tick = 0;
  bool missing = false;
};

class DeltaResolver {
 public:
  // Keeps the last `frames` frames (the server deltas against one of its last 16; the default
  // leaves room for acknowledgements still on their way), at most max_joints joints per frame.
  explicit DeltaResolver(size_t frames = 32, size_t max_joints = 1u << 16, size_t max_characters = 1u << 14);

  // Resolves frame's delta records in place (other formats are left alone).
  DeltaResolution resolve(guff::v1::Frame& frame);
  // Forgets every baseline (a new stream).
  void reset() {
    history_.clear();
    headers_.clear();
  }
  // Before a frame object is read into again: takes its positions back into the pool compact
  // headers are restored from (at most as many as a resolved frame has used), so that the parse,
  // which would free them, does not, and the next restore does not allocate.
  void recycle(guff::v1::Frame& frame);

 private:
  net::JointsHistory history_;
  net::HeaderHistory headers_;
  net::PositionPool positions_;
  size_t pool_bound_ = 0;  // twice the most compact headers one frame has held
  std::vector<net::JointCode> codes_;
};

}  // namespace guff::client
