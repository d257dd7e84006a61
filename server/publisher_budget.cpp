// The publisher's bandwidth budgets (ClientReport.max_kbps; docs/network.md "Bandwidth budget").
//
// Each budgeted stream has a token bucket of bytes, refilled at max_kbps x 125 bytes per second of
// world time and at most `depth` deep: one frame interval's worth plus one record (so any second of
// frames spends at most one second's worth plus a record and the last frame's estimation error,
// which the bucket then owes), or the frame's overhead plus a record when that is more (a budget
// too small for that still sends a character now and then). Each frame, every character of the interest
// adds its weight to its accumulator. The order: first the characters never sent or whose state,
// sequence or following sequence changed since they were last sent, first come first served (one
// point per frame waited, plus the accumulator); then (delta formats) those whose last record is about to leave the
// 16-frame history (keep-alive: their next record would otherwise be a key, 3 to 5 times the
// bytes, and a budget that sent keys round robin would never get back to deltas); then the
// others by accumulated priority. They are taken in that order while their estimated
// records fit the bucket; the first that does
// not fit ends the frame (so the top of the order is never starved: the bucket fills up to it).
// A sent character's accumulator restarts at zero; a deferred one keeps its sum and its last sent
// state, so a change is never lost, only delayed.
#include <algorithm>
#include <cmath>

#include "publisher.h"
#include "publisher_internal.h"
#include "server_limits.h"

namespace guff::server {

using namespace detail;  // publisher_internal.h

namespace {

// The order of the candidates: by tier, then by priority.
enum Tier : uint8_t {
  kChanged,   // never sent, or its state, sequence or following sequence changed since it was last sent
  kExpiring,  // delta formats: its last record is about to leave the history
  kOther,
};

// The weight of a character at `pos` for a stream: 1 / (1 + (d / kBudgetNearDistance)^2) at
// distance d from the eye (as its size on screen), times kBudgetOutOfViewWeight outside the view
// cone. No eye (no view, no radius interest): every character weighs 1.
float weight(const StreamSettings& s, const Vec3& pos) {
  Vec3 eye;
  if (s.has_view) {
    eye = s.eye;
  } else if (s.interest.kind == Interest::Kind::kRadius) {
    eye = s.interest.centre;
  } else {
    return 1.0f;
  }
  const Vec3 to = pos - eye;
  const float d = glm::length(to);
  const float r = d / limits::kBudgetNearDistance;
  float w = 1.0f / (1.0f + r * r);  // as a character's size on screen falls off
  if (s.has_view && s.cos_half_angle > -1.0f && d > 1e-3f && glm::dot(to, s.forward) < s.cos_half_angle * d)
    w *= limits::kBudgetOutOfViewWeight;
  return w;
}

}  // namespace

Publisher::Candidate Publisher::candidate(const StreamSettings& s, const world::CharacterView& v, uint32_t pick,
                                          size_t estimate) const {
  Candidate c{};
  c.id = v.id;
  c.pick = pick;
  c.weight = weight(s, v.world.translation);
  c.state = static_cast<uint32_t>(std::max(0, v.type->fsm().find_state(v.state)));
  c.sequence = static_cast<uint32_t>(std::max(0, v.type->find_sequence(v.sequence)));
  c.following = v.following.empty() ? -1 : v.type->find_sequence(v.following);
  c.estimate = static_cast<uint32_t>(estimate);
  return c;
}

size_t Publisher::select_budgeted(const world::World& world, StreamDesc& s, Due& d) {
  BudgetState& b = s.budget;
  const double now = world.time();
  const uint64_t tick = world.tick_count();
  const double fps = s.settings.fps;
  const double rate = static_cast<double>(s.settings.max_kbps) * 125.0;  // bytes per second
  if (b.window.empty()) b.window.resize(static_cast<size_t>(limits::kMaxReportedFps) + 1);
  if (b.max_kbps != s.settings.max_kbps) {  // a new budget starts with one frame's worth
    b.max_kbps = s.settings.max_kbps;
    b.tokens = rate / fps;
    b.last_time = now;
  }
  // The second before this frame: [now - 1 s, now) (with room for the world clock's rounding).
  while (b.window_count > 0 && b.window[b.window_head].time < now - 1.0 - 1e-6) {
    b.window_bytes -= b.window[b.window_head].bytes;
    b.window_head = (b.window_head + 1) % b.window.size();
    --b.window_count;
  }
  // Each candidate's accumulator and urgency against the entries (both in ascending id order),
  // and its estimate: its last record's size when that was recent enough for a delta format to
  // still hold a baseline (and always for the others), else the format's estimate.
  std::sort(candidates_.begin(), candidates_.end(), [](const Candidate& x, const Candidate& y) { return x.id < y.id; });
  const bool delta =
      s.settings.format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA || s.settings.format == guff::v1::POSE_STATE;
  // (POSE_STATE's absolute records are only about 1.4 times its deltas: no keep-alive for it.)
  const bool keep_alive = s.settings.format == guff::v1::POSE_JOINTS_QUANTIZED_DELTA;
  const double interval = tick_rate_ / fps;  // ticks between frames
  const double recent_ticks = (limits::kDeltaHistoryFrames - 2) * interval;
  const double keep_alive_ticks = (limits::kDeltaHistoryFrames - 5) * interval;
  size_t e = 0, largest = 0;
  for (Candidate& c : candidates_) {
    while (e < b.entries.size() && b.entries[e].id < c.id) ++e;
    const BudgetState::Entry* old = e < b.entries.size() && b.entries[e].id == c.id ? &b.entries[e] : nullptr;
    c.accumulated = (old != nullptr ? old->accumulated : 0.0f) + c.weight;
    c.priority = c.accumulated;
    const bool known = old != nullptr && old->sent_tick != 0;
    const bool recent = known && static_cast<double>(tick - old->sent_tick) <= recent_ticks;
    if (!delta) {
      if (known && old->bytes > 0) c.estimate = old->bytes;
    } else if (recent) {  // a delta: its last one's size, or (after a key) the stream's deltas'
      c.estimate = !old->key ? old->bytes : b.delta_bytes > 0.0f ? static_cast<uint32_t>(b.delta_bytes) : c.estimate;
    } else if (b.key_bytes > 0.0f) {  // a key
      c.estimate = std::max(c.estimate, static_cast<uint32_t>(b.key_bytes));
    }
    const bool expiring = keep_alive && recent && static_cast<double>(tick - old->sent_tick) >= keep_alive_ticks;
    c.waiting_since = 0;
    if (!known || old->state != c.state || old->sequence != c.sequence || old->following != c.following) {
      // First come, first served (a far one too, however busy the others are): one per frame waited.
      c.tier = kChanged;
      c.waiting_since = old != nullptr && old->waiting_since != 0 ? old->waiting_since : tick;
      c.priority += static_cast<float>(static_cast<double>(tick - c.waiting_since) / interval);
    } else if (expiring) {
      c.tier = kExpiring;
      c.priority += 1.0f;
    } else {
      c.tier = kOther;
    }
    c.chosen = false;
    largest = std::max<size_t>(largest, c.estimate);
  }
  // The frame's overhead: head and tail (<= 64 bytes), framing, and the deferred ids (all of them
  // at first; each chosen character takes its id off).
  size_t overhead = 64 + limits::kFramingBytes;
  for (size_t i = 0; i < candidates_.size(); ++i)
    overhead += varint_size(candidates_[i].id - (i == 0 ? 0 : candidates_[i - 1].id));
  // One frame's worth, and what a frame that stopped short of its next record left (at most that
  // record), so the budget is spent in whole records over the frames; at least one record more
  // than the frame's overhead, so that some character always gets through.
  const double depth = std::max(rate / fps, static_cast<double>(overhead)) + static_cast<double>(largest);
  b.tokens = std::min(b.tokens + rate * std::max(0.0, now - b.last_time), depth);
  b.last_time = now;
  cand_order_.resize(candidates_.size());
  for (size_t i = 0; i < cand_order_.size(); ++i) cand_order_[i] = static_cast<uint32_t>(i);
  std::sort(cand_order_.begin(), cand_order_.end(), [this](uint32_t x, uint32_t y) {
    const Candidate& a = candidates_[x];
    const Candidate& c = candidates_[y];
    if (a.tier != c.tier) return a.tier < c.tier;
    if (a.priority != c.priority) return a.priority > c.priority;
    return a.id < c.id;
  });
  double spend = static_cast<double>(overhead);
  for (uint32_t i : cand_order_) {
    Candidate& c = candidates_[i];
    const double cost = static_cast<double>(c.estimate) - 1.0;  // (its gap leaves the deferred list)
    if (spend + cost > b.tokens) break;
    spend += cost;
    c.chosen = true;
  }
  // The proposal (ascending id), the deferred ids (ascending), and the chosen picks in their
  // original order.
  b.proposed.clear();
  size_t deferred = 0;
  world::CharacterId previous = 0;  // Frame.deferred_id_gaps: each id less the one before
  e = 0;
  for (const Candidate& c : candidates_) {
    while (e < b.entries.size() && b.entries[e].id < c.id) ++e;
    const BudgetState::Entry* old = e < b.entries.size() && b.entries[e].id == c.id ? &b.entries[e] : nullptr;
    if (c.chosen) {
      b.proposed.push_back(
          BudgetState::Entry{c.id, 0.0f, c.estimate, false, tick, c.state, c.sequence, c.following, 0});
    } else {
      BudgetState::Entry kept = old != nullptr ? *old : BudgetState::Entry{c.id, 0.0f, 0, false, 0, 0, 0, -1, 0};
      kept.accumulated = c.accumulated;
      kept.waiting_since = c.waiting_since;
      b.proposed.push_back(kept);
      deferred_.push_back(c.id - previous);
      previous = c.id;
      ++deferred;
    }
  }
  std::sort(candidates_.begin(), candidates_.end(),
            [](const Candidate& x, const Candidate& y) { return x.pick < y.pick; });
  uint32_t out = d.begin;
  for (const Candidate& c : candidates_)
    if (c.chosen) pick_jobs_[out++] = pick_jobs_[c.pick];
  pick_jobs_.resize(out);
  d.end = out;
  d.budgeted = true;
  d.deferred_end = static_cast<uint32_t>(deferred_.size());
  s.schedule.deferred += deferred;
  return static_cast<size_t>(spend);
}

void Publisher::account_budgeted(const world::World& world, size_t k, size_t size) {
  const Due& due = due_[k];
  BudgetState& b = due_streams_[k]->budget;
  const uint32_t cost = static_cast<uint32_t>(size + limits::kFramingBytes);
  b.tokens -= cost;
  if (b.window_count == b.window.size()) {  // (cannot happen: at most max fps frames a second)
    b.window_bytes -= b.window[b.window_head].bytes;
    b.window_head = (b.window_head + 1) % b.window.size();
    --b.window_count;
  }
  b.window[(b.window_head + b.window_count) % b.window.size()] = BudgetState::Sent{world.time(), cost};
  ++b.window_count;
  b.window_bytes += cost;
  // Each sent record's real size, for its next estimate.
  for (uint32_t p = due.begin; p < due.end; ++p) {
    const uint32_t j = picks_[p];
    const uint32_t slot = pick_slot_[p];
    const size_t length = slot == kNoSlot ? record_length_[j] : pick_length_[slot];
    const auto it = std::lower_bound(b.entries.begin(), b.entries.end(), jobs_[j].id,
                                     [](const BudgetState::Entry& x, world::CharacterId id) { return x.id < id; });
    const bool key = slot != kNoSlot && pick_key_[slot] != 0;
    if (it != b.entries.end() && it->id == jobs_[j].id) {
      it->bytes = static_cast<uint32_t>(length);
      it->key = key;
    }
    if (slot == kNoSlot) continue;
    float& average = key ? b.key_bytes : b.delta_bytes;
    average = average > 0.0f ? 0.9f * average + 0.1f * static_cast<float>(length) : static_cast<float>(length);
  }
}

}  // namespace guff::server
