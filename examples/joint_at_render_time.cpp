// examples/joint_at_render_time.cpp — the guff::client SDK in one page: connect, subscribe at 60 fps
// to quantized joints, and at the application's own render times print one joint's world position,
// interpolated between the frames received.
//
//   joint_at_render_time [--server HOST:PORT] [--token T] [--joint NAME] [--frames N] [--hz RATE]
//                        [--delay-frames D]
//
// --delay-frames: how many stream intervals the render time trails the server (default 2, the SDK's
// default; more rides out longer network or scheduling stalls at the cost of latency).
//
// Prints one line per rendered frame: "frame N id ID joint NAME at X Y Z (state S)" plus
// " extrapolated" or " held" when the render time ran past the newest frame received.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "guff/client/connection.h"
#include "guff/client/interpolator.h"
#include "guff/client/pose.h"
#include "guff/client/subscription.h"
#include "guff/client/types.h"

int main(int argc, char** argv) {
  guff::client::ConnectOptions connect;
  std::string joint_name = "head";
  int frames = 120;
  double hz = 60.0;
  double delay_frames = 2.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--server") connect.address = value;
    else if (flag == "--token") connect.token = value;
    else if (flag == "--joint") joint_name = value;
    else if (flag == "--frames") frames = std::atoi(value.c_str());
    else if (flag == "--hz") hz = std::atof(value.c_str());
    else if (flag == "--delay-frames") delay_frames = std::atof(value.c_str());
    else return std::fprintf(stderr, "unknown flag %s\n", flag.c_str()), 2;
  }
  auto connection = guff::client::Connection::open(connect);
  if (!connection.ok()) return std::fprintf(stderr, "%s\n", connection.error().message.c_str()), 1;

  // The types: skeletons, bind poses, state and sequence names.
  guff::v1::ListTypesReply reply;
  const grpc::Status listed = connection->stub().ListTypes(connection->context().get(), {}, &reply);
  if (!listed.ok()) return std::fprintf(stderr, "ListTypes: %s\n", listed.error_message().c_str()), 1;
  auto table = guff::client::TypeTable::build(reply);
  if (!table.ok()) return std::fprintf(stderr, "%s\n", table.error().message.c_str()), 1;
  auto types = std::make_shared<const guff::client::TypeTable>(std::move(*table));

  // Frames arrive on the SDK's thread and go straight into the interpolator.
  // The ring must hold the delay's frames and a few more, or the render time falls before the oldest.
  if (!(delay_frames >= 0.0 && delay_frames <= 60.0))
    return std::fprintf(stderr, "--delay-frames must be in [0, 60]\n"), 2;
  guff::client::InterpolatorOptions interpolation;
  interpolation.delay_frames = delay_frames;
  interpolation.ring_frames = std::max(8, static_cast<int>(std::ceil(delay_frames)) + 4);
  guff::client::Interpolator interpolator(types, interpolation);
  guff::client::SubscribeOptions options;
  options.fps = 60;
  options.format = guff::v1::POSE_JOINTS_QUANTIZED;
  auto subscription =
      guff::client::Subscription::start(*connection, options,
                                        [&](const guff::v1::Frame& frame, const guff::client::FrameMeta& meta) {
                                          interpolator.push(frame, meta.received_steady_ns);
                                        });
  if (!subscription.ok()) return std::fprintf(stderr, "%s\n", subscription.error().message.c_str()), 1;

  // The render loop: ask for the pose at the render time, wherever the frames are.
  using Clock = std::chrono::steady_clock;
  const auto step = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / hz));
  guff::client::CharacterPose pose;
  guff::client::SampleInfo info;
  std::vector<uint32_t> ids;
  std::vector<guff::Transform> model;
  auto next = Clock::now();
  for (int rendered = 0; rendered < frames;) {
    std::this_thread::sleep_until(next += step);
    interpolator.ids(ids);
    if (ids.empty()) continue;  // nothing received yet
    const int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
    if (!interpolator.sample(ids.front(), now, pose, &info) || !pose.has_pose) continue;
    const int joint = pose.type->joint(joint_name);
    if (joint < 0)
      return std::fprintf(stderr, "type %s has no joint %s\n", pose.type->name.c_str(), joint_name.c_str()), 1;
    model.resize(pose.local.size());
    guff::client::local_to_model(pose.type->parents, pose.local, model);
    const guff::Vec3 p = guff::transform_point(pose.world(), model[static_cast<size_t>(joint)].translation);
    std::printf("frame %d id %u joint %s at %.3f %.3f %.3f (state %s)%s\n", rendered++, pose.id, joint_name.c_str(),
                static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z),
                std::string(pose.type->state_name(pose.state_index)).c_str(),
                info.extrapolated ? " extrapolated"
                : info.clamped    ? " held"
                                  : "");
  }
  const guff::client::Stats stats = (*subscription)->stats();
  std::printf("received %llu frames, %.1f fps, latency p99 %.2f ms, server drops %llu\n",
              static_cast<unsigned long long>(stats.frames), stats.fps, stats.latency.p99_ms,
              static_cast<unsigned long long>(stats.server_drops));
  return 0;
}
