#pragma once
// `guff load --reference HOST:PORT` (issue 12 item 4): the pose error a client shows, against the
// authoritative pose. The reference is one more stream from the same guffd over another path (on
// a shaped link: an unshaped second address), POSE_LOCAL_F32 at the load clients' fps: the poses
// a perfect client of that rate (no latency, no loss, no quantization) shows, on the same frame
// grid (docs/network.md "Adaptive timing"). It keeps each character's world joint positions for
// its last kKeep frames.
//
// At each frame a load client receives (the moment it would show it), every character it holds
// is measured: the largest distance in the world between a joint as shown and the same joint
//  - in the newest reference pose at the tick the server was at that moment (the frame's tick plus
//    its latency in ticks; the clocks must agree, as on one machine): the *display* error, latency,
//    skipped frames and a budget's deferrals included;
//  - in the reference pose of the shown pose's own tick: the *coding* error, what the format's
//    quantization alone costs (0 for POSE_LOCAL_F32).
// `lag` is how many ticks the shown pose is behind the display tick. A measurement waits until
// the reference holds both ticks (at most kPending frames of them; more are dropped and counted).
//
// Thread-safety: the reference's subscription writes on its thread; the other calls may come
// from any thread.

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <span>
#include <unordered_map>
#include <vector>

#include "guff/base/math.h"
#include "guff/base/result.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"

namespace guff::cli {

// A character's joints in the world as a client shows them, and the tick of the frame they came in.
struct ShownPose {
  uint64_t tick = 0;
  std::vector<Vec3> joints;
};

// A character's world joint positions from a decoded joint-format record (false: not decodable).
bool world_joints(const client::TypeTable& types, const guff::v1::CharacterFrame& c, std::vector<Transform>& local,
                  std::vector<Transform>& model, std::vector<Vec3>& out);
// The same from parent-relative joints sampled otherwise (POSE_STATE: client::LocalSampler) and
// the record's header (its position and heading).
bool world_joints_of_local(const client::TypeInfo& type, const guff::v1::CharacterFrame& c,
                           std::span<const Transform> local, std::vector<Transform>& model, std::vector<Vec3>& out);

// The largest distance between a joint of `a` and the same joint of `b` (world units).
double largest_distance(std::span<const Vec3> a, std::span<const Vec3> b);

class ReferencePoses {
 public:
  static constexpr size_t kKeep = 256;      // frames per character (8.5 s at 30 fps)
  static constexpr size_t kPending = 4096;  // character measurements waiting for their ticks
  struct Figures {
    std::vector<double> display, coding, lag;  // world units, world units, ticks
    uint64_t unresolved = 0;                   // waited too long (ticks the reference no longer or never held)
  };

  // `fps`: the load clients'; `tick_rate`: the server's ticks per second (ServerInfo.tick_rate_hz).
  static Result<std::unique_ptr<ReferencePoses>> start(const client::Connection& connection,
                                                       const guff::v1::ListTypesReply& types,
                                                       const std::vector<uint32_t>& ids, double fps, double tick_rate);
  ~ReferencePoses();

  // Every pose `shown` at the moment a frame (tick `tick`, sampled at `sampled_unix_ns` on the
  // server's clock) was received at `received_unix_ns`: queued, measured into `into` as the
  // reference's poses come (the caller owns `into`; pass the same one each time).
  void measure(const std::unordered_map<uint32_t, ShownPose>& shown, uint64_t tick, int64_t sampled_unix_ns,
               int64_t received_unix_ns, Figures* into);
  // Stops the reference and measures what can be; the rest counts as unresolved.
  void stop();

 private:
  struct Pose {
    uint64_t tick;
    std::vector<Vec3> joints;
  };
  struct Pending {
    uint32_t id;
    uint64_t shown_tick, display_tick;
    std::vector<Vec3> joints;
    Figures* into;
  };
  ReferencePoses(client::TypeTable table, double tick_rate) : table_(std::move(table)), tick_rate_(tick_rate) {}
  void receive(const guff::v1::Frame& f);
  void resolve_locked(bool final);  // under mu_
  // The newest pose at or before `tick` (exact: of `tick` itself), or null.
  const Pose* find_locked(uint32_t id, uint64_t tick, bool exact) const;

  const client::TypeTable table_;
  const double tick_rate_;
  std::unique_ptr<client::Subscription> sub_;
  std::vector<Transform> local_, model_;  // the subscription thread's scratch
  std::mutex mu_;
  std::unordered_map<uint32_t, std::deque<Pose>> history_;  // oldest first
  uint64_t newest_ = 0;                                     // the newest tick received
  std::deque<Pending> pending_;                             // in display-tick order (nearly)
  std::vector<std::vector<Vec3>> spare_;  // measured pendings' joint buffers, reused (no allocation once warm)
};

}  // namespace guff::cli
