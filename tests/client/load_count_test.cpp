// guff load --count-only (client/load_count.h): the frame scan reads a Frame's tick, sample time,
// drops and character count from protobuf's own bytes and refuses damaged ones; end to end, the
// counting clients see the frames, characters and bytes the decoding clients see.
#include <gtest/gtest.h>

#include <string>

#include "../../client/load_count.h"
#include "guff/base/json_reader.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

guff::v1::Frame sample_frame(int characters) {
  guff::v1::Frame f;
  f.set_tick(123456789);
  f.set_server_time(2057.25);
  f.set_sampled_unix_ns(1'765'000'000'123'456'789);
  f.set_drops(17);
  f.set_fps(30.0);
  for (int i = 0; i < characters; ++i) {
    guff::v1::CharacterFrame* c = f.add_characters();
    c->set_id(static_cast<uint32_t>(i + 1));
    c->set_state_index(2);
    c->set_pose(std::string(200, static_cast<char>(i)));
  }
  return f;
}

bool scan(const std::string& bytes, cli::FrameScan& out) {
  return cli::scan_frame(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), out);
}

TEST(LoadCountScan, ReadsTheFramesTopLevelFields) {
  const std::string bytes = sample_frame(3).SerializeAsString();
  cli::FrameScan got;
  ASSERT_TRUE(scan(bytes, got));
  EXPECT_EQ(got.tick, 123456789u);
  EXPECT_EQ(got.sampled_unix_ns, 1'765'000'000'123'456'789);
  EXPECT_EQ(got.drops, 17u);
  EXPECT_EQ(got.characters, 3u);
  // Zero fields are absent from the bytes and scan as zero.
  ASSERT_TRUE(scan(guff::v1::Frame().SerializeAsString(), got));
  EXPECT_EQ(got.tick, 0u);
  EXPECT_EQ(got.drops, 0u);
  EXPECT_EQ(got.characters, 0u);
}

TEST(LoadCountScan, RefusesTruncatedOrBadBytes) {
  const std::string bytes = sample_frame(2).SerializeAsString();
  cli::FrameScan got;
  size_t refused = 0;
  // Every proper prefix that cuts a field refuses; a cut between fields scans (fewer fields).
  for (size_t n = 1; n < bytes.size(); ++n)
    if (!scan(bytes.substr(0, n), got)) ++refused;
  EXPECT_GT(refused, bytes.size() / 2);
  EXPECT_FALSE(scan(bytes.substr(0, bytes.size() - 1), got));  // the fps double loses a byte
  EXPECT_FALSE(scan(std::string("\x0f\x01", 2), got));         // wire type 7 does not exist
  EXPECT_FALSE(scan(std::string("\x08\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff", 11), got));  // an 11-byte varint
}

double number_at(const JsonValue& object, const char* key) {
  const JsonMember* m = object.find(key);
  EXPECT_NE(m, nullptr) << key;
  return m == nullptr ? -1.0 : m->value.number;
}

TEST(LoadCountOnly, CountsWhatTheDecodingClientsSee) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  const std::string guff = bin_path("guff") + " ";
  const std::string common = "load --json --clients 2 --characters 3 --fps 30 --seconds 2 --server " + server.address();
  std::string counted, decoded, err;
  ASSERT_EQ(run_command(guff + common + " --count-only", &counted, &err), 0) << err << counted;
  ASSERT_EQ(run_command(guff + common, &decoded, &err), 0) << err << decoded;
  auto c = read_json(counted, "guff load --count-only");
  ASSERT_TRUE(c.ok()) << c.error().to_string() << "\n" << counted;
  auto d = read_json(decoded, "guff load");
  ASSERT_TRUE(d.ok()) << d.error().to_string() << "\n" << decoded;
  const JsonMember* flag = c->find("decoded");
  ASSERT_NE(flag, nullptr) << counted;
  EXPECT_EQ(flag->value.type, JsonValue::Type::kBool);
  EXPECT_FALSE(flag->value.boolean) << counted;
  flag = d->find("decoded");
  ASSERT_NE(flag, nullptr) << decoded;
  EXPECT_TRUE(flag->value.boolean) << decoded;
  EXPECT_EQ(number_at(*c, "errors"), 0.0) << counted;
  EXPECT_GT(number_at(*c, "frames"), 0.0) << counted;
  // Each frame holds the 3 characters: counted by their records, the bytes per character-frame
  // are the decoding clients' (the same poses' sizes; quantized joints vary by a few bytes).
  const double per_character = number_at(*c, "bytes_per_character_frame");
  const double decoded_per_character = number_at(*d, "bytes_per_character_frame");
  EXPECT_GT(per_character, 0.0) << counted;
  EXPECT_NEAR(per_character, decoded_per_character, 0.15 * decoded_per_character) << counted << decoded;
  const JsonMember* latency = c->find("latency_ms");
  ASSERT_NE(latency, nullptr) << counted;
  EXPECT_GT(number_at(latency->value, "p50"), 0.0) << counted;  // sampled_unix_ns was read
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
