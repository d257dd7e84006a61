// A game outside the tree, built against an installed Guff (find_package(guff CONFIG)): builds
// the sample soldier's CharacterType through guff::authoring, ticks a guff::runtime World and
// checks the pose, then opens a guff::client Connection (no server needed). Exit code 0 = pass.
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <type_traits>
#include <vector>

#include "guff/client/connection.h"
#include "guff/client/interpolator.h"
#include "guff/client/pose.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"
#include "guff/config/character_type.h"
#include "guff/sample/soldier.h"
#include "guff/world/world.h"

// guff::base's compile definitions reach the consumer: without them its inline math would see
// another glm::vec layout and length type than the libraries were built with.
#ifndef GLM_FORCE_XYZW_ONLY
#error "guff::base does not carry GLM_FORCE_XYZW_ONLY to its consumers"
#endif
static_assert(std::is_same_v<glm::length_t, std::size_t>, "GLM_FORCE_SIZE_T_LENGTH did not propagate");
static_assert(__cplusplus >= 202002L, "guff's targets must require C++20");

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAIL: %s\n", what);
    ++failures;
  }
}

bool finite(const guff::Transform& t) {
  const float v[] = {t.translation.x, t.translation.y, t.translation.z, t.rotation.x,
                     t.rotation.y,    t.rotation.z,    t.rotation.w};
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void runtime_and_authoring() {
  auto type = guff::config::sample_character_type(guff::sample::make_soldier());
  check(type.ok(), "the sample soldier's CharacterType builds");
  if (!type.ok()) return;
  const guff::world::CharacterType& t = **type;
  check(t.num_joints() > 0, "the soldier has joints");

  guff::world::World world;
  check(world.add_type(*type).ok(), "World::add_type");
  auto id = world.spawn(t.name());
  check(id.ok(), "World::spawn");
  if (!id.ok()) return;

  constexpr int kTicks = 60;
  constexpr double kDt = 1.0 / 60.0;
  world.tick(kDt);
  const std::vector<guff::Transform> first(world.view(*id).model.begin(), world.view(*id).model.end());
  for (int i = 1; i < kTicks; ++i) world.tick(kDt);

  const guff::world::CharacterView v = world.view(*id);
  check(v.type == &t, "the view names the spawned type");
  check(world.tick_count() == kTicks, "tick_count counts the ticks");
  check(v.model.size() == size_t(t.num_joints()) && v.local.size() == size_t(t.num_joints()),
        "one model and one local transform per joint");
  // The one authoritative clock advances by dt * fps_ref per tick.
  check(std::abs(v.clock - kTicks * kDt * t.fps_ref()) < 1e-9, "the clock is ticks * dt * fps_ref");
  bool all_finite = true, moved = false;
  for (size_t j = 0; j < v.model.size(); ++j) {
    all_finite = all_finite && finite(v.model[j]);
    const guff::Vec3 d = v.model[j].translation - first[j].translation;
    moved = moved || (d.x * d.x + d.y * d.y + d.z * d.z) > 1e-8f;
  }
  check(all_finite, "the pose is finite");
  check(moved, "the pose animates between the first and the last tick");
  std::printf("runtime: %s, %d joints, state %.*s, sequence %.*s, clock %.3f\n", t.name().c_str(), t.num_joints(),
              int(v.state.size()), v.state.data(), int(v.sequence.size()), v.sequence.data(), v.clock);
}

void client() {
  guff::client::ConnectOptions bad;
  bad.timeout = 0.0;
  check(!guff::client::Connection::open(bad).ok(), "Connection::open rejects a zero timeout");

  guff::client::ConnectOptions options;
  options.address = "127.0.0.1:1";  // nobody listens: gRPC connects lazily, so open() succeeds
  options.timeout = 2.0;
  options.token = "consumer";
  auto connection = guff::client::Connection::open(options);
  check(connection.ok(), "Connection::open");
  if (!connection.ok()) return;
  auto context = connection->context();
  check(context != nullptr, "Connection::context");
  check(context->deadline() > std::chrono::system_clock::now(), "the context has a deadline");
  guff::v1::GetServerInfoRequest request;
  guff::v1::ServerInfo info;
  const grpc::Status status = connection->stub().GetServerInfo(context.get(), request, &info);
  check(!status.ok(), "a call to a port nobody listens on fails");
  std::printf("client: GetServerInfo on %s -> status %d\n", options.address.c_str(), int(status.error_code()));
}

// README.md's SDK snippet ("Using Guff as a library"), line for line between the markers
// (tests/client/readme_snippet_test.cpp), so the README cannot drift from the installed headers. Compiled, not run (it
// needs a guffd).
int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
[[maybe_unused]] void readme_snippet(uint32_t id, std::vector<guff::Transform>& model) {
  // README snippet begins
  namespace gc = guff::client;
  auto conn = gc::Connection::open(gc::ConnectOptions{}).value();  // 127.0.0.1:7777 unless set
  guff::v1::ListTypesReply reply;
  conn.stub().ListTypes(conn.context().get(), {}, &reply);
  auto types = std::make_shared<const gc::TypeTable>(gc::TypeTable::build(reply).value());
  gc::Interpolator poses(types);  // a small ring per character, the server clock
  auto on_frame = [&](const guff::v1::Frame& f, const gc::FrameMeta& m) { poses.push(f, m.received_steady_ns); };
  gc::SubscribeOptions options;
  options.fps = 60, options.format = guff::v1::POSE_JOINTS_QUANTIZED;
  auto sub = gc::Subscription::start(conn, options, on_frame).value();
  // each render frame:
  gc::CharacterPose pose;
  if (poses.sample(id, steady_now_ns(), pose))                  // slerped between frames, <= 1 frame extrapolated
    gc::local_to_model(pose.type->parents, pose.local, model);  // then the skinning palette
  // README snippet ends
  sub->stop();
}

}  // namespace

int main() {
  runtime_and_authoring();
  client();
  if (failures != 0) {
    std::fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  std::printf("consumer: all checks passed\n");
  return 0;
}
