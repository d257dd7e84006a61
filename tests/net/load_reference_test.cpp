// guff load --reference against the real guffd (client/load_reference.h): each shown character is
// measured against the authoritative pose of a second stream. Over loopback the poses of the same
// tick differ by the format's coding error alone: none for POSE_LOCAL_F32 and for POSE_STATE
// sampled locally, more (but well
// under 1.5 % of the soldier's height) for the quantized joints; the display error adds the motion
// of the ticks the shown pose is behind the server's tick at the moment it is shown.
#include <cstring>
#include <string>

#include "net/net_support.h"

namespace guff::test {
namespace {

double number_after(const std::string& out, const std::string& key) {
  const auto at = out.find(key);
  return at == std::string::npos ? -1.0 : std::stod(out.substr(at + key.size()));
}

TEST(LoadReference, ThePoseErrorIsTheCodingErrorAtTheSameTick) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  const std::string guff = std::string(GUFF_BIN_DIR) + "/guff ";
  const std::string at = " --server " + server.address() + " --reference " + server.address();
  std::string out, err;
  // 8 soldiers, half patrolling (load spawns them), watched at 30 fps on the 60 Hz world.
  ASSERT_EQ(run_command(guff + "load --json --clients 1 --characters 8 --fps 30 --seconds 2 --format local" + at, &out,
                        &err),
            0)
      << err;
  ASSERT_NE(out.find("\"pose_error\": {\"display\": {\"mean\": "), std::string::npos) << out;
  EXPECT_NE(out.find("\"coding\": {\"mean\": 0.000, \"p99\": 0.000, \"max\": 0.000"), std::string::npos)
      << "POSE_LOCAL_F32 is the reference's pose at its own tick: " << out;
  EXPECT_GT(number_after(out, "\"samples\": "), 100.0) << "every shown pose is measured: " << out;
  EXPECT_GE(number_after(out, "\"lag_ticks\": {\"mean\": "), 0.0) << out;
  EXPECT_LE(number_after(out, "\"unresolved\": "), number_after(out, "\"samples\": ") / 10.0)
      << "nearly every measurement finds its ticks: " << out;
  const double local_display = number_after(out, "\"display\": {\"mean\": ");
  ASSERT_EQ(run_command(guff + "load --json --clients 1 --characters 8 --fps 30 --seconds 2 --format quantized" + at,
                        &out, &err),
            0)
      << err;
  const double quantized_coding = number_after(out, "\"coding\": {\"mean\": ");
  const auto max_at = out.find("\"max\": ", out.find("\"coding\": "));
  ASSERT_NE(max_at, std::string::npos) << out;
  const double quantized_coding_max = std::stod(out.substr(max_at + std::strlen("\"max\": ")));
  EXPECT_GT(quantized_coding, 0.0) << "the quantization shows at the same tick: " << out;
  // (A sanity limit, not a documented bound: under 1.5 % of the soldier's height; 0.51 measured.)
  EXPECT_LT(quantized_coding_max, 1.0) << "the soldier is about 72 tall: " << out;
  std::printf("[ reference] local: display mean %.3f; quantized: coding mean %.4f max %.4f\n", local_display,
              quantized_coding, quantized_coding_max);
  // POSE_STATE sampled locally (client::LocalSampler) is the reference's pose bit for bit.
  ASSERT_EQ(run_command(guff + "load --json --clients 1 --characters 8 --fps 30 --seconds 2 --format state" + at, &out,
                        &err),
            0)
      << err;
  EXPECT_NE(out.find("\"unsampled\": 0, "), std::string::npos) << out;
  EXPECT_NE(out.find("\"coding\": {\"mean\": 0.000, \"p99\": 0.000, \"max\": 0.000"), std::string::npos)
      << "a locally sampled pose is the server's: " << out;
  EXPECT_GT(number_after(out, "\"samples\": "), 100.0) << out;
  // A format without joints cannot be compared.
  EXPECT_EQ(run_command(guff + "load --clients 1 --seconds 1 --format none" + at, &out, &err), 1);
  EXPECT_NE(err.find("--reference needs a joint format"), std::string::npos) << err;
  // Nor can frames that are counted, not decoded.
  EXPECT_EQ(run_command(guff + "load --clients 1 --seconds 1 --format quantized --count-only" + at, &out, &err), 1);
  EXPECT_NE(err.find("--reference needs decoded frames; drop --count-only"), std::string::npos) << err;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
