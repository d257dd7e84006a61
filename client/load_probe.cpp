// EventProbe (load_probe.h has what it measures and how).
#include "load_probe.h"

#include <grpcpp/grpcpp.h>

#include <chrono>

namespace guff::cli {
namespace {

// Far from the load's grid (which starts at the origin) and from the demo's soldiers.
constexpr float kProbeX = 1.0e6f, kProbeY = 1.0e6f, kProbeRadius = 2000.0f;
constexpr auto kGuard = std::chrono::seconds(2);

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

EventProbe::~EventProbe() { finish(); }

bool EventProbe::start(double fps, guff::v1::PoseFormat format) {
  guff::v1::ListTypesReply types;
  if (grpc::Status s = c_.stub().ListTypes(c_.context().get(), {}, &types); !s.ok()) {
    result_.error = "ListTypes: " + s.error_message();
    return false;
  }
  for (int t = 0; t < types.types_size(); ++t) {
    const auto& type = types.types(t);
    if (type.name() != "soldier") continue;
    type_index_ = static_cast<uint32_t>(t);
    for (int i = 0; i < type.states_size(); ++i) {
      if (type.states(i) == "alert") alert_ = i;
      if (type.states(i) == "shot") shot_ = i;
      if (type.states(i) == "idle") idle_ = i;
    }
  }
  if (alert_ < 0 || shot_ < 0 || idle_ < 0) {
    result_.error = "the server has no soldier type with idle, alert and shot states";
    return false;
  }
  client::SubscribeOptions so;
  so.fps = fps;
  so.format = format;
  so.interest = client::Interest::sphere(kProbeX, kProbeY, 0.0f, kProbeRadius);
  so.reconnect = false;
  auto sub = client::Subscription::start(c_, so, [this](const guff::v1::Frame& f, const client::FrameMeta& m) {
    on_frame(f, m);
  });
  if (!sub.ok()) {
    result_.error = sub.error().message;
    return false;
  }
  sub_ = std::move(*sub);
  thread_ = std::thread([this] { run(); });
  return true;
}

void EventProbe::finish() {
  {
    std::lock_guard lock(mu_);  // a waiter checks stop_ under the lock: no lost wake-up
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (sub_) sub_->stop();
  sub_.reset();
}

void EventProbe::on_frame(const guff::v1::Frame& f, const client::FrameMeta& m) {
  std::lock_guard lock(mu_);
  for (const auto& ch : f.characters()) {
    first_seen_.try_emplace(ch.id(), m.received_steady_ns);
    if (ch.id() == armed_id_ && seen_ns_ == 0 && armed_state_ >= 0 &&
        ch.state_index() == static_cast<uint32_t>(armed_state_) && ch.type_index() == type_index_)
      seen_ns_ = m.received_steady_ns;
  }
  cv_.notify_all();
}

template <class Send>
bool EventProbe::measure(Kind& kind, uint32_t id, int state, Send send) {
  {
    std::lock_guard lock(mu_);
    armed_id_ = id;
    armed_state_ = state;
    seen_ns_ = 0;
  }
  const int64_t sent = steady_ns();
  const uint32_t spawned = send();
  if (spawned == 0) return false;
  std::unique_lock lock(mu_);
  int64_t seen = 0;
  const bool got = cv_.wait_for(lock, kGuard, [&] {
    if (state < 0) {
      const auto it = first_seen_.find(spawned);
      seen = it == first_seen_.end() ? 0 : it->second;
    } else {
      seen = seen_ns_;
    }
    return seen != 0 || stop_.load();
  });
  if (got && seen != 0) kind.ms.push_back(static_cast<double>(seen - sent) * 1e-6);
  else if (!stop_.load()) ++kind.missed;
  return true;
}

void EventProbe::run() {
  guff::v1::Guff::Stub& stub = c_.stub();  // thread-safe (gRPC stubs are)
  auto command = [&](guff::v1::CommandRequest req) -> uint32_t {
    guff::v1::CommandReply reply;
    return stub.Command(c_.context().get(), req, &reply).ok() ? 1u : 0u;
  };
  for (uint32_t k = 0; !stop_.load(); ++k) {
    // Spawn: the new character's first frame.
    uint32_t id = 0;
    if (!measure(result_.spawn, 0, -1, [&]() -> uint32_t {
          guff::v1::SpawnRequest req;
          req.set_type("soldier");
          req.mutable_position()->set_x(kProbeX);
          req.mutable_position()->set_y(kProbeY);
          req.set_state("idle");
          guff::v1::SpawnReply reply;
          if (!stub.Spawn(c_.context().get(), req, &reply).ok()) return 0;
          id = reply.id();
          return id;
        })) {
      ++result_.spawn.missed;  // refused (admission) or failed: try again a little later
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    // Commands at varied phases of the tick (a few ms apart, not on a grid).
    const auto pause = [&] { std::this_thread::sleep_for(std::chrono::milliseconds(3 + (k * 7) % 17)); };
    pause();
    guff::v1::CommandRequest event;
    event.mutable_event()->set_id(id);
    event.mutable_event()->set_event("detect");
    measure(result_.event, id, alert_, [&] { return command(event); });
    pause();
    guff::v1::CommandRequest damage;
    damage.mutable_damage()->set_id(id);
    damage.mutable_damage()->set_hits(1);
    measure(result_.damage, id, shot_, [&] { return command(damage); });
    pause();
    guff::v1::CommandRequest force;
    force.mutable_force_state()->set_id(id);
    force.mutable_force_state()->set_state("idle");
    measure(result_.state, id, idle_, [&] { return command(force); });
    guff::v1::DespawnRequest req;
    req.set_id(id);
    guff::v1::DespawnReply reply;
    (void)stub.Despawn(c_.context().get(), req, &reply);
    {
      std::lock_guard lock(mu_);
      first_seen_.erase(id);
    }
    pause();
  }
}

}  // namespace guff::cli
