#include "guff/client/interpolator.h"

#include <algorithm>
#include <cmath>

#include "guff/client/pose.h"
#include "guff/wire/pose_codec.h"

namespace guff::client {

// ---- ServerClock ---------------------------------------------------------------------------------
void ServerClock::start(double o, double server_time, double local_time) {
  valid_ = true;
  offset_ = o;
  last_local_ = local_time;
  last_server_ = server_time;
  window_start_ = local_time;
  window_max_ = -std::numeric_limits<double>::infinity();
  window_count_ = 0;
}

void ServerClock::clear() {
  valid_ = false;
  offset_ = 0.0;
  window_count_ = 0;
}

ServerClock::Update ServerClock::observe(double server_time, double local_time) {
  const double o = server_time - local_time;
  if (!valid_) {
    start(o, server_time, local_time);
    return Update::kFirst;
  }
  // A world clock never goes back while a server runs; a frame far earlier than the estimate
  // allows (more than reset_seconds less delay than the fastest frame so far) is a jump.
  if (server_time < last_server_ || o > offset_ + options_.reset_seconds) {
    ++resets_;
    start(o, server_time, local_time);
    return Update::kReset;
  }
  const double elapsed = std::max(0.0, local_time - last_local_);
  offset_ = std::max(o, offset_ - options_.follow_rate * elapsed);
  // A run of frames every one of which is slower than the estimate by the slack. A frame within
  // the slack ends it; a run that lasts `window` seconds and holds window_frames frames proves the
  // base delay grew (a new route, a server whose ticks now run late), and the estimate drops to
  // the run's fastest frame. A late burst after a stall is a run too short in local time.
  if (o >= offset_ - options_.slack) {
    window_count_ = 0;
  } else {
    if (window_count_ == 0) {
      window_start_ = local_time;
      window_max_ = o;
    }
    window_max_ = std::max(window_max_, o);
    ++window_count_;
    if (window_count_ >= options_.window_frames && local_time - window_start_ >= options_.window) {
      offset_ = window_max_;
      window_count_ = 0;
    }
  }
  last_local_ = local_time;
  last_server_ = server_time;
  return Update::kTracked;
}

// ---- Interpolator: storage -------------------------------------------------------------------------
struct Interpolator::Entry {
  double time = 0.0;  // Frame.server_time
  double clock = 0.0;
  double frame = 0.0;
  Vec3 position{0.0f};
  float heading = 0.0f;
  uint32_t state = 0, sequence = 0;
  int32_t following = -1;
  float blend_weight = 0.0f;
  bool has_pose = false;
};

// One character: a ring of up to ring_frames entries in `capacity` = ring_frames + 1 physical places
// (a new frame is decoded into the free place and committed only when it decodes, so a malformed
// pose never destroys the oldest frame).
struct Interpolator::Slot {
  uint32_t id = 0;
  const TypeInfo* type = nullptr;  // null: free or not yet initialised
  size_t joints = 0;
  int head = 0, count = 0;
  int32_t active_pos = -1;
  double last_seen = 0.0;  // server time of the newest frame that held the character
  std::vector<Entry> entries;
  std::vector<Transform> poses;

  const Entry& at(int k, int capacity) const { return entries[size_t((head + k) % capacity)]; }
  std::span<const Transform> pose_at(int k, int capacity) const {
    return {poses.data() + size_t((head + k) % capacity) * joints, joints};
  }
};

namespace {

uint32_t hash_id(uint32_t id) {
  uint32_t x = id * 0x9e3779b1u;
  return x ^ (x >> 15);
}

float shortest_angle(float from, float to) { return std::remainder(to - from, 6.28318530717958647692f); }

}  // namespace

Transform CharacterPose::world() const { return Transform{position, net::rotation_of_heading(heading)}; }

Interpolator::Interpolator(std::shared_ptr<const TypeTable> types, InterpolatorOptions options)
    : options_(options), types_(std::move(types)), clock_(options.clock) {
  options_.ring_frames = std::clamp(options_.ring_frames, 2, 64);
  options_.max_characters = std::clamp<size_t>(options_.max_characters, 1, size_t(1) << 20);
  options_.max_extrapolation_frames = std::clamp(options_.max_extrapolation_frames, 0.0, 1.0);
  if (!(options_.forget_after > 0.0)) options_.forget_after = 2.0;
  slots_.resize(options_.max_characters);
  free_.reserve(options_.max_characters);
  active_.reserve(options_.max_characters);
  size_t buckets = 16;
  while (buckets < 2 * options_.max_characters) buckets *= 2;
  table_.assign(buckets, -1);
  forget_all();
}

Interpolator::~Interpolator() = default;

void Interpolator::set_types(std::shared_ptr<const TypeTable> types) {
  std::lock_guard<std::mutex> lock(mutex_);
  types_ = std::move(types);
  forget_all();
  clock_.clear();
  have_origin_ = have_frame_ = false;
  interval_ = 0.0;
}

void Interpolator::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  forget_all();
  clock_.clear();
  have_origin_ = have_frame_ = false;
  interval_ = 0.0;
}

void Interpolator::forget_all() {
  for (int32_t a : active_) {
    slots_[size_t(a)].type = nullptr;
    slots_[size_t(a)].count = 0;
    slots_[size_t(a)].active_pos = -1;
  }
  active_.clear();
  free_.clear();
  for (size_t i = slots_.size(); i-- > 0;) free_.push_back(static_cast<int32_t>(i));
  std::fill(table_.begin(), table_.end(), -1);
}

int32_t Interpolator::find(uint32_t id) const {
  const size_t mask = table_.size() - 1;
  for (size_t i = hash_id(id) & mask;; i = (i + 1) & mask) {
    const int32_t s = table_[i];
    if (s < 0) return -1;
    if (slots_[size_t(s)].id == id) return s;
  }
}

int32_t Interpolator::acquire(uint32_t id, double server_time) {
  if (free_.empty()) {
    // At the cap: evict the character seen longest ago, unless it is in this very frame.
    int32_t oldest = -1;
    for (int32_t a : active_)
      if (oldest < 0 || slots_[size_t(a)].last_seen < slots_[size_t(oldest)].last_seen) oldest = a;
    if (oldest < 0 || !(slots_[size_t(oldest)].last_seen < server_time)) return -1;
    release(oldest);
    ++stats_.evicted;
  }
  const int32_t s = free_.back();
  free_.pop_back();
  Slot& slot = slots_[size_t(s)];
  slot.id = id;
  slot.type = nullptr;
  slot.count = 0;
  slot.active_pos = static_cast<int32_t>(active_.size());
  active_.push_back(s);
  const size_t mask = table_.size() - 1;
  size_t i = hash_id(id) & mask;
  while (table_[i] >= 0) i = (i + 1) & mask;
  table_[i] = s;
  return s;
}

void Interpolator::release(int32_t s) {
  Slot& slot = slots_[size_t(s)];
  // Backward-shift deletion (no tombstones, so lookups stay short however many come and go).
  const size_t mask = table_.size() - 1;
  size_t i = hash_id(slot.id) & mask;
  while (table_[i] != s) i = (i + 1) & mask;
  table_[i] = -1;
  for (size_t j = (i + 1) & mask; table_[j] >= 0; j = (j + 1) & mask) {
    const size_t home = hash_id(slots_[size_t(table_[j])].id) & mask;
    const bool stays = i <= j ? (i < home && home <= j) : (i < home || home <= j);
    if (stays) continue;
    table_[i] = table_[j];
    table_[j] = -1;
    i = j;
  }
  const int32_t pos = slot.active_pos;
  active_[size_t(pos)] = active_.back();
  slots_[size_t(active_[size_t(pos)])].active_pos = pos;
  active_.pop_back();
  slot.type = nullptr;
  slot.count = 0;
  slot.active_pos = -1;
  free_.push_back(s);
}

double Interpolator::delay_locked() const {
  return options_.delay_seconds > 0.0 ? options_.delay_seconds : options_.delay_frames * interval_;
}

// ---- push --------------------------------------------------------------------------------------------
PushResult Interpolator::push(const guff::v1::Frame& frame, int64_t received_steady_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  PushResult result;
  ++stats_.frames;
  if (!have_origin_) {
    have_origin_ = true;
    origin_ns_ = received_steady_ns;
  }
  const double local = static_cast<double>(received_steady_ns - origin_ns_) * 1e-9;
  const double s = frame.server_time();
  if (clock_.observe(s, local) == ServerClock::Update::kReset) {
    forget_all();
    result.clock_reset = true;
    have_frame_ = false;
  }
  if (frame.fps() > 0.0) interval_ = 1.0 / frame.fps();
  else if (have_frame_ && s > last_frame_time_) interval_ = s - last_frame_time_;
  last_frame_time_ = s;
  have_frame_ = true;

  const int capacity = options_.ring_frames + 1;
  for (const guff::v1::CharacterFrame& c : frame.characters()) {
    const TypeInfo* type = types_ ? types_->at(c.type_index()) : nullptr;
    if (type == nullptr) {
      ++result.rejected;
      ++stats_.rejected;
      continue;
    }
    int32_t si = find(c.id());
    if (si < 0) si = acquire(c.id(), s);
    if (si < 0) {
      ++result.rejected;
      ++stats_.dropped;
      continue;
    }
    Slot& slot = slots_[size_t(si)];
    if (slot.type != type) {  // new, or the id now names a character of another type: start over
      slot.type = type;
      slot.joints = type->num_joints();
      slot.head = slot.count = 0;
      slot.entries.resize(size_t(capacity));
      slot.poses.resize(size_t(capacity) * slot.joints);
    }
    if (slot.count > 0 && !(s > slot.at(slot.count - 1, capacity).time)) {
      ++stats_.stale;
      continue;
    }
    const int phys = (slot.head + slot.count) % capacity;
    Entry& e = slot.entries[size_t(phys)];
    e.has_pose = false;
    if (is_joint_format(c.format())) {
      const std::span<Transform> pose(slot.poses.data() + size_t(phys) * slot.joints, slot.joints);
      if (decode_local(*type, c, pose) != DecodeStatus::kOk) {
        ++result.rejected;
        ++stats_.rejected;
        if (slot.count == 0) release(si);
        continue;
      }
      e.has_pose = true;
    }
    e.time = s;
    e.clock = c.clock();
    e.frame = c.frame();
    e.position = Vec3(c.position().x(), c.position().y(), c.position().z());
    e.heading = c.heading();
    e.state = c.state_index();
    e.sequence = c.sequence_index();
    e.following = c.following_index();
    e.blend_weight = c.blend_weight();
    if (slot.count == options_.ring_frames) slot.head = (slot.head + 1) % capacity;
    else ++slot.count;
    slot.last_seen = s;
    ++result.accepted;
  }
  // A budget's deferred characters (Frame.deferred_id_gaps) are still there: they hold their last
  // frames, and are not forgotten.
  uint32_t deferred = 0;
  for (uint32_t gap : frame.deferred_id_gaps()) {
    deferred += gap;
    const int32_t si = find(deferred);
    if (si >= 0) slots_[size_t(si)].last_seen = s;
  }
  // Characters absent for forget_after seconds of server time.
  for (size_t k = active_.size(); k-- > 0;) {
    const int32_t a = active_[k];
    if (slots_[size_t(a)].last_seen < s - options_.forget_after) {
      release(a);
      ++stats_.forgotten;
    }
  }
  return result;
}

// ---- sample ------------------------------------------------------------------------------------------
bool Interpolator::sample(uint32_t id, int64_t render_steady_ns, CharacterPose& out, SampleInfo* info) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!clock_.valid()) return false;
  const double local = static_cast<double>(render_steady_ns - origin_ns_) * 1e-9;
  return sample_locked(id, clock_.server_time(local) - delay_locked(), out, info);
}

bool Interpolator::sample_at(uint32_t id, double server_time, CharacterPose& out, SampleInfo* info) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sample_locked(id, server_time, out, info);
}

double Interpolator::server_time_at(int64_t render_steady_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!clock_.valid()) return std::numeric_limits<double>::quiet_NaN();
  const double local = static_cast<double>(render_steady_ns - origin_ns_) * 1e-9;
  return clock_.server_time(local) - delay_locked();
}

namespace {

// The discrete fields and the frame's own values.
void copy_fields(const auto& e, CharacterPose& out) {
  out.state_index = e.state;
  out.sequence_index = e.sequence;
  out.following_index = e.following;
  out.blend_weight = e.blend_weight;
  out.frame = e.frame;
}

}  // namespace

bool Interpolator::sample_locked(uint32_t id, double s, CharacterPose& out, SampleInfo* info) const {
  const int32_t si = find(id);
  if (si < 0) return false;
  const Slot& slot = slots_[size_t(si)];
  const int n = slot.count;
  if (n == 0 || slot.type == nullptr) return false;
  const int capacity = options_.ring_frames + 1;
  SampleInfo inf;
  inf.server_time = s;
  inf.frames = n;
  inf.delay = delay_locked();
  out.id = id;
  out.type = slot.type;
  out.type_index = slot.type->index;

  // Choose the two entries and the weight of the later one (w > 1: extrapolating).
  int ia = 0, ib = 0;
  double w = 0.0;
  const Entry& oldest = slot.at(0, capacity);
  const Entry& newest = slot.at(n - 1, capacity);
  if (!(s > oldest.time)) {  // also NaN: hold the oldest
    ia = ib = 0;
    inf.clamped = !(s == oldest.time);
  } else if (s >= newest.time) {
    ia = ib = n - 1;
    const double past = s - newest.time;
    if (past > 0.0 && n >= 2) {
      ia = n - 2;
      const double spacing = newest.time - slot.at(ia, capacity).time;
      const double limit = options_.max_extrapolation_frames * (interval_ > 0.0 ? interval_ : spacing);
      w = 1.0 + std::min(past, limit) / spacing;
      inf.extrapolated = past <= limit && limit > 0.0;
      inf.clamped = past > limit;
      if (w == 1.0) ia = ib;  // no extrapolation allowed: the newest, held
    } else {
      inf.clamped = past > 0.0;
      w = 1.0;
    }
  } else {
    ib = n - 1;
    while (ib > 0 && slot.at(ib - 1, capacity).time > s) --ib;
    ia = ib - 1;
    const double ta = slot.at(ia, capacity).time, tb = slot.at(ib, capacity).time;
    w = (s - ta) / (tb - ta);
  }
  const Entry& a = slot.at(ia, capacity);
  const Entry& b = slot.at(ib, capacity);
  inf.from_time = a.time;
  inf.to_time = b.time;
  inf.t = static_cast<float>(w);
  inf.state_changed = a.state != b.state;
  inf.sequence_changed = a.sequence != b.sequence;

  const float u = static_cast<float>(w);
  const bool extrapolating = w > 1.0;
  // Extrapolation goes on from b by e = w - 1 of the step a -> b.
  const float e = static_cast<float>(w - 1.0);
  if (ia == ib) {
    out.position = b.position;
    out.heading = b.heading;
    out.clock = b.clock;
  } else if (extrapolating) {
    out.position = b.position + (b.position - a.position) * e;
    out.heading = b.heading + shortest_angle(a.heading, b.heading) * e;
    out.clock = b.clock + (b.clock - a.clock) * (w - 1.0);
  } else {
    out.position = a.position + (b.position - a.position) * u;
    out.heading = a.heading + shortest_angle(a.heading, b.heading) * u;
    out.clock = a.clock + (b.clock - a.clock) * w;
  }
  copy_fields(w >= 1.0 ? b : a, out);

  const bool pose_a = a.has_pose, pose_b = b.has_pose;
  out.has_pose = pose_a || pose_b;
  out.local.resize(out.has_pose ? slot.joints : 0);
  if (out.has_pose) {
    const std::span<const Transform> pa = slot.pose_at(ia, capacity), pb = slot.pose_at(ib, capacity);
    if (ia == ib || !pose_a || !pose_b) {
      const std::span<const Transform> only = pose_b ? pb : pa;
      std::copy(only.begin(), only.end(), out.local.begin());
    } else if (extrapolating) {
      for (size_t j = 0; j < slot.joints; ++j) {
        Quat qa = pa[j].rotation;
        const Quat& qb = pb[j].rotation;
        if (glm::dot(qa, qb) < 0.0f) qa = -qa;      // the short way (see the header)
        const Quat step = glm::conjugate(qa) * qb;  // qb = qa * step: the frame's step, joint frame
        out.local[j].rotation = qb * slerp(Quat(1.0f, 0.0f, 0.0f, 0.0f), step, e);
        out.local[j].translation = pb[j].translation + (pb[j].translation - pa[j].translation) * e;
      }
    } else {
      for (size_t j = 0; j < slot.joints; ++j) {
        out.local[j].rotation = slerp(pa[j].rotation, pb[j].rotation, u);  // shortest arc
        out.local[j].translation = pa[j].translation + (pb[j].translation - pa[j].translation) * u;
      }
    }
  }
  if (info != nullptr) *info = inf;
  return true;
}

void Interpolator::ids(std::vector<uint32_t>& out) const {
  std::lock_guard<std::mutex> lock(mutex_);
  out.clear();
  for (int32_t a : active_) out.push_back(slots_[size_t(a)].id);
}

InterpolatorStats Interpolator::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  InterpolatorStats s = stats_;
  s.clock_resets = clock_.resets();
  s.characters = active_.size();
  s.clock_valid = clock_.valid();
  s.clock_offset = clock_.offset();
  s.delay = delay_locked();
  s.interval = interval_;
  return s;
}

}  // namespace guff::client
