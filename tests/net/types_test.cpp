// guffd serving character types from configuration files (--types / "types"), besides the
// built-in soldier: parsed, resolved, loaded, listed, spawned and streamed by the real server.
#include <filesystem>
#include <fstream>
#include <string>

#include "guff/wire/pose_codec.h"
#include "guffd_config.h"
#include "guffd_flags.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// `guff sample DIR`, then the configuration renamed: a second, file-loaded type ("trooper").
std::string trooper_config(const std::string& dir) {
  std::string out, err;
  EXPECT_EQ(run_command(bin_path("guff") + " sample " + dir, &out, &err), 0) << err;
  std::string json = read_file(dir + "/soldier.character.json");
  const auto at = json.find("\"name\": \"soldier\"");
  EXPECT_NE(at, std::string::npos);
  json.replace(at, std::string("\"name\": \"soldier\"").size(), "\"name\": \"trooper\"");
  write(dir + "/trooper.character.json", json);
  return dir + "/trooper.character.json";
}

TEST(GuffdTypes, ConfigListAndFlagResolveAndValidate) {
  auto r = server::parse_guffd_config(R"({"types": ["a/one.json", "/abs/two.json"]})", "g.json", "/etc/guff");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->types.size(), 2u);
  EXPECT_EQ(r->types[0], "/etc/guff/a/one.json");
  EXPECT_EQ(r->types[1], "/abs/two.json");
  // Printed and read back, the list survives.
  auto again = server::parse_guffd_config(server::guffd_config_json(*r), "g.json", "/elsewhere");
  ASSERT_TRUE(again.ok()) << again.error().to_string();
  EXPECT_EQ(again->types, r->types);
  // Flags: comma-separated, replacing the file's list.
  ASSERT_TRUE(server::apply_guffd_flag(*r, "types", "/x/a.json,/x/b.json").ok());
  EXPECT_EQ(r->types, (std::vector<std::string>{"/x/a.json", "/x/b.json"}));
  // Wrong shapes name the key.
  for (const char* bad : {R"({"types": "one.json"})", R"({"types": [1]})", R"({"types": [""]})"}) {
    auto b = server::parse_guffd_config(bad, "g.json", "/etc");
    ASSERT_FALSE(b.ok()) << bad;
    EXPECT_NE(b.error().to_string().find("types: expected"), std::string::npos) << b.error().to_string();
  }
  EXPECT_FALSE(server::apply_guffd_flag(*r, "types", "a.json,,b.json").ok());
}

TEST(GuffdTypes, ServerLoadsListsSpawnsAndStreamsAFileType) {
  const std::string dir = temp_dir("guffd-types");
  const std::string config = trooper_config(dir);
  Guffd server({"--types", config});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &types).ok());
  ASSERT_EQ(types.types_size(), 2);
  EXPECT_EQ(types.types(0).name(), "soldier");
  EXPECT_EQ(types.types(1).name(), "trooper");
  EXPECT_EQ(types.types(1).parents_size(), 77);
  guff::v1::SpawnRequest req;
  req.set_type("trooper");
  req.set_state("patrol");
  guff::v1::SpawnReply reply;
  ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok());
  auto ctx = context(10);
  auto stream = stub->Stream(ctx.get());
  auto r = report(30, guff::v1::POSE_JOINTS_QUANTIZED);
  r.mutable_interest()->mutable_ids()->add_ids(reply.id());
  ASSERT_TRUE(stream->Write(r));
  guff::v1::Frame f;
  ASSERT_TRUE(stream->Read(&f));
  ASSERT_EQ(f.characters_size(), 1);
  const auto& ch = f.characters(0);
  EXPECT_EQ(ch.type_index(), 1u);
  // Spawned in patrol, which ends after one walk cycle (then idle): a first frame that a loaded
  // machine delays past the cycle shows idle. Either way the index names a state of the type.
  const std::string state = types.types(1).states(static_cast<int>(ch.state_index()));
  EXPECT_TRUE(state == "patrol" || state == "idle") << state;
  const auto& bind = types.types(1).bind_local();
  std::vector<Transform> bind_local(77), pose(77);
  for (size_t j = 0; j < 77; ++j) {
    const int b = static_cast<int>(j) * 7;
    bind_local[j] = {Vec3(bind[b], bind[b + 1], bind[b + 2]), Quat(bind[b + 6], bind[b + 3], bind[b + 4], bind[b + 5])};
  }
  EXPECT_TRUE(net::decode_joints_quantized(ch.pose(), bind_local, pose));
  ctx->TryCancel();
  (void)stream->Finish();
  EXPECT_EQ(server.stop(), 0);
}

TEST(GuffdTypes, ABadTypeFileStopsTheServerWithItsLocation) {
  const std::string dir = temp_dir("guffd-types-bad");
  write(dir + "/broken.json", "{\n  \"name\": \"x\",\n  \"sequences\": 3\n}\n");
  std::string out, err;
  EXPECT_EQ(run_command(bin_path("guffd") + " --listen 127.0.0.1:0 --types " + dir + "/broken.json", &out, &err), 1);
  EXPECT_NE(err.find("broken.json"), std::string::npos) << err;
  // A second type named like the built-in one is refused by name.
  std::string json = read_file(trooper_config(dir));
  const auto at = json.find("\"name\": \"trooper\"");
  json.replace(at, std::string("\"name\": \"trooper\"").size(), "\"name\": \"soldier\"");
  write(dir + "/dup.character.json", json);
  EXPECT_EQ(run_command(bin_path("guffd") + " --listen 127.0.0.1:0 --types " + dir + "/dup.character.json", &out, &err),
            1);
  EXPECT_NE(err.find("soldier"), std::string::npos) << err;
}

}  // namespace
}  // namespace guff::test
