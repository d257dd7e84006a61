// guff load --reference: the authoritative poses a load client's are measured against
// (load_reference.h).
#include "load_reference.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "guff/client/pose.h"
#include "online_common.h"

namespace guff::cli {

bool world_joints_of_local(const client::TypeInfo& type, const guff::v1::CharacterFrame& c,
                           std::span<const Transform> local, std::vector<Transform>& model, std::vector<Vec3>& out) {
  const size_t n = type.num_joints();
  model.resize(n);
  if (local.size() != n || !client::local_to_model(type.parents, local, model)) return false;
  const Transform world = client::world_transform(c);  // the character's place: root motion counts too
  out.resize(n);
  for (size_t j = 0; j < n; ++j) out[j] = world.rotation * model[j].translation + world.translation;
  return true;
}

bool world_joints(const client::TypeTable& types, const guff::v1::CharacterFrame& c, std::vector<Transform>& local,
                  std::vector<Transform>& model, std::vector<Vec3>& out) {
  const client::TypeInfo* type = types.at(c.type_index());
  if (type == nullptr) return false;
  local.resize(type->num_joints());
  return client::decode_local(*type, c, local) == client::DecodeStatus::kOk &&
         world_joints_of_local(*type, c, local, model, out);
}

Result<std::unique_ptr<ReferencePoses>> ReferencePoses::start(const client::Connection& connection,
                                                              const guff::v1::ListTypesReply& types,
                                                              const std::vector<uint32_t>& ids, double fps,
                                                              double tick_rate) {
  auto table = client::TypeTable::build(types);
  if (!table.ok()) return table.error();
  if (!(tick_rate > 0.0)) return Error{"", 0, 0, "the server did not say its tick rate"};
  std::unique_ptr<ReferencePoses> r(new ReferencePoses(std::move(*table), tick_rate));
  ReferencePoses* self = r.get();
  auto sub =
      client::Subscription::start(connection, stream_options(fps, guff::v1::POSE_LOCAL_F32, ids),
                                  [self](const guff::v1::Frame& f, const client::FrameMeta&) { self->receive(f); });
  if (!sub.ok()) return sub.error();
  r->sub_ = std::move(*sub);
  return r;
}

ReferencePoses::~ReferencePoses() { stop(); }

void ReferencePoses::stop() {
  // The last frames' display ticks come after them: up to 2 s for the reference to reach them.
  for (int i = 0; i < 200 && sub_; ++i) {
    {
      std::lock_guard lock(mu_);
      if (pending_.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (sub_) sub_->stop();
  std::lock_guard lock(mu_);
  resolve_locked(true);
}

void ReferencePoses::receive(const guff::v1::Frame& f) {
  for (const guff::v1::CharacterFrame& c : f.characters()) {
    Pose p{f.tick(), {}};
    if (!world_joints(table_, c, local_, model_, p.joints)) continue;
    std::lock_guard lock(mu_);
    std::deque<Pose>& h = history_[c.id()];
    if (!h.empty() && h.back().tick >= p.tick) continue;  // (a reconnect's repeat)
    h.push_back(std::move(p));
    if (h.size() > kKeep) h.pop_front();
  }
  std::lock_guard lock(mu_);
  newest_ = std::max(newest_, f.tick());
  resolve_locked(false);
}

double largest_distance(std::span<const Vec3> a, std::span<const Vec3> b) {
  double worst = 0.0;
  for (size_t j = 0; j < a.size() && j < b.size(); ++j)
    worst = std::max(worst, static_cast<double>(glm::length(a[j] - b[j])));
  return worst;
}

const ReferencePoses::Pose* ReferencePoses::find_locked(uint32_t id, uint64_t tick, bool exact) const {
  const auto it = history_.find(id);
  if (it == history_.end()) return nullptr;
  const std::deque<Pose>& h = it->second;
  const auto after = std::upper_bound(h.begin(), h.end(), tick, [](uint64_t t, const Pose& p) { return t < p.tick; });
  if (after == h.begin()) return nullptr;  // older than the history
  const Pose& at = *std::prev(after);      // the newest at or before `tick`
  return !exact || at.tick == tick ? &at : nullptr;
}

void ReferencePoses::measure(const std::unordered_map<uint32_t, ShownPose>& shown, uint64_t tick,
                             int64_t sampled_unix_ns, int64_t received_unix_ns, Figures* into) {
  // The tick the server was at when the frame arrived: its own, plus its latency in ticks.
  const double latency_ticks = static_cast<double>(received_unix_ns - sampled_unix_ns) * 1e-9 * tick_rate_;
  const uint64_t display = tick + static_cast<uint64_t>(std::max(0.0, std::floor(latency_ticks)));
  std::lock_guard lock(mu_);
  for (const auto& [id, pose] : shown) {
    if (pending_.size() >= kPending) {
      ++into->unresolved;
      continue;
    }
    std::vector<Vec3> joints;
    if (!spare_.empty()) {
      joints.swap(spare_.back());
      spare_.pop_back();
    }
    joints.assign(pose.joints.begin(), pose.joints.end());  // within the reused buffer's capacity
    pending_.push_back(Pending{id, pose.tick, std::max(display, pose.tick), std::move(joints), into});
  }
  resolve_locked(false);
}

void ReferencePoses::resolve_locked(bool final) {
  while (!pending_.empty()) {
    Pending& p = pending_.front();
    if (!final && p.display_tick > newest_) break;  // not yet received (or never: the end resolves it)
    const Pose* now = find_locked(p.id, p.display_tick, false);
    const Pose* own = find_locked(p.id, p.shown_tick, true);
    if (now == nullptr || own == nullptr || now->joints.size() != p.joints.size()) {
      ++p.into->unresolved;
    } else {
      p.into->display.push_back(largest_distance(p.joints, now->joints));
      p.into->coding.push_back(largest_distance(p.joints, own->joints));
      p.into->lag.push_back(static_cast<double>(p.display_tick - p.shown_tick));
    }
    if (spare_.size() < kPending) spare_.push_back(std::move(p.joints));
    pending_.pop_front();
  }
}

}  // namespace guff::cli
