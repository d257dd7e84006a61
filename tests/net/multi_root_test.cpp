// A character type whose skeleton has several roots (issue 14 item 1), served by the real guffd
// from a --types file: ListTypes lists the roots as parent -1, and a client decodes the quantized
// joints, composes them down ListTypes' parents and gets the pose the core computes for the
// frame the server says it sampled; the float joints and skinned vertices agree too.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/playback/sequence.h"
#include "guff/rig/skeleton.h"
#include "guff/wire/pose_codec.h"
#include "guff/world/character_type.h"
#include "net/net_support.h"
#include "support/multi_root.h"

namespace guff::test {
namespace {

namespace mr = multi_root;

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string twin_config(const std::string& dir) {
  write(dir + "/twin.md5mesh", mr::kMesh);
  write(dir + "/twin.md5anim", mr::kAnim);
  write(dir + "/twin.character.json", R"({
  "name": "twin",
  "mesh": "twin.md5mesh",
  "sequences": [{"name": "idle", "anim": "twin.md5anim", "cycles": true, "segments": [20, 20]}],
  "states": [{"name": "stand", "sequences": ["idle"]}],
  "fsm": {"initial_state": "stand"}
})");
  return dir + "/twin.character.json";
}

// What the core computes for the twin at playback frame `frame`: local and model joints, vertices.
struct Expected {
  std::vector<Transform> local, model;
  std::vector<Vec3> vertices;
};
Expected expected_at(const world::CharacterType& type, double frame) {
  Expected e;
  const size_t nj = size_t(type.skeleton().num_joints());
  e.local.resize(nj);
  e.model.resize(nj);
  std::vector<JointMatrix> palette(nj);
  e.vertices.resize(size_t(type.mesh()->num_vertices()));
  const playback::Sequence& s = type.sequences()[0];
  EXPECT_TRUE((SampleJob{&s.clip(), s.keyframe_position(frame), e.local}.run()));
  EXPECT_TRUE((LocalToModelJob{&type.skeleton(), e.local, e.model}.run()));
  EXPECT_TRUE((SkinJob{type.mesh(), e.model, palette, e.vertices, {}}.run()));
  return e;
}

// Reads frames until one carries the character; its entry.
bool read_character(grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>& stream,
                    guff::v1::CharacterFrame& out) {
  guff::v1::Frame f;
  for (int i = 0; i < 50 && stream.Read(&f); ++i) {
    if (f.characters_size() == 1) {
      out = f.characters(0);
      return true;
    }
  }
  return false;
}

TEST(GuffdMultiRoot, ServesAndStreamsASkeletonWithThreeRoots) {
  const std::string dir = temp_dir("guffd-multi-root");
  const std::string config = twin_config(dir);
  auto loaded = config::load_character_type(config);
  ASSERT_TRUE(loaded) << loaded.error().to_string();
  const world::CharacterType& type = **loaded;

  Guffd server({"--types", config});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(stub->ListTypes(context().get(), {}, &types).ok());
  ASSERT_EQ(types.types_size(), 2);
  const auto& info = types.types(1);
  ASSERT_EQ(info.name(), "twin");
  ASSERT_EQ(info.parents_size(), mr::kJoints);
  for (int j = 0; j < mr::kJoints; ++j) EXPECT_EQ(info.parents(j), mr::kParents[size_t(j)]) << j;
  ASSERT_EQ(info.bind_local_size(), 7 * mr::kJoints);
  std::vector<Transform> bind_local(mr::kJoints);
  for (int j = 0; j < mr::kJoints; ++j) {
    const auto& b = info.bind_local();
    const int i = 7 * j;
    bind_local[size_t(j)] = {Vec3(b[i], b[i + 1], b[i + 2]), Quat(b[i + 6], b[i + 3], b[i + 4], b[i + 5])};
  }
  // A root's bind pose relative to its parent is its model-space one: prop at (30, 0, 0).
  EXPECT_EQ(bind_local[3].translation, Vec3(30, 0, 0));

  guff::v1::SpawnRequest req;
  req.set_type("twin");
  req.set_state("stand");
  guff::v1::SpawnReply reply;
  ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok());

  // Quantized joints, composed by the client down ListTypes' parents.
  {
    auto ctx = context(10);
    auto stream = stub->Stream(ctx.get());
    auto r = report(30, guff::v1::POSE_JOINTS_QUANTIZED);
    r.mutable_interest()->mutable_ids()->add_ids(reply.id());
    ASSERT_TRUE(stream->Write(r));
    for (int n = 0; n < 3; ++n) {
      guff::v1::CharacterFrame ch;
      ASSERT_TRUE(read_character(*stream, ch));
      ASSERT_EQ(ch.format(), guff::v1::POSE_JOINTS_QUANTIZED);
      std::vector<Transform> local(mr::kJoints), model(mr::kJoints);
      ASSERT_TRUE(net::decode_joints_quantized(ch.pose(), bind_local, local));
      for (int j = 0; j < mr::kJoints; ++j) {
        const int p = info.parents(j);
        model[size_t(j)] = p < 0 ? local[size_t(j)] : compose(model[size_t(p)], local[size_t(j)]);
      }
      const Expected e = expected_at(type, ch.frame());
      for (int j = 0; j < mr::kJoints; ++j) {
        // Bounds of the format (pose_codec.h): translations within 1/65535 of the range (here at
        // most 30), rotations 0.0056 rad per joint; composed over at most three joints of 20 units.
        EXPECT_LT(rotation_angle_between(local[size_t(j)].rotation, e.local[size_t(j)].rotation),
                  net::kMaxRotationError)
            << "joint " << j << " at frame " << ch.frame();
        EXPECT_NEAR(glm::length(local[size_t(j)].translation - e.local[size_t(j)].translation), 0.0f, 2e-3f) << j;
        EXPECT_NEAR(glm::length(model[size_t(j)].translation - e.model[size_t(j)].translation), 0.0f, 0.25f) << j;
      }
      // The roots that are not joint 0 arrive where the anim puts them, not re-based.
      EXPECT_NEAR(glm::length(model[5].translation - Vec3(0, -8, 2)), 0.0f, 2e-3f);
      EXPECT_NEAR(model[3].translation.x, 30.0f, 2e-3f);
      EXPECT_NEAR(glm::length(model[4].translation - model[3].translation - Vec3(0, 0, 5)), 0.0f, 0.05f);
    }
    ctx->TryCancel();
    (void)stream->Finish();
  }
  // Float joints in model space and skinned vertices: the core's values for the sampled frame.
  for (const auto format : {guff::v1::POSE_MODEL_F32, guff::v1::POSE_VERTICES_F32}) {
    auto ctx = context(10);
    auto stream = stub->Stream(ctx.get());
    auto r = report(30, format);
    r.mutable_interest()->mutable_ids()->add_ids(reply.id());
    ASSERT_TRUE(stream->Write(r));
    guff::v1::CharacterFrame ch;
    ASSERT_TRUE(read_character(*stream, ch));
    ASSERT_EQ(ch.format(), format);
    const Expected e = expected_at(type, ch.frame());
    if (format == guff::v1::POSE_MODEL_F32) {
      std::vector<Transform> model(mr::kJoints);
      ASSERT_TRUE(net::decode_joints_f32(ch.pose(), model));
      for (int j = 0; j < mr::kJoints; ++j) {
        EXPECT_NEAR(glm::length(model[size_t(j)].translation - e.model[size_t(j)].translation), 0.0f, 1e-4f) << j;
        EXPECT_LT(rotation_angle_between(model[size_t(j)].rotation, e.model[size_t(j)].rotation), 1e-5f) << j;
      }
    } else {
      std::vector<Vec3> vertices(mr::kVertices);
      ASSERT_TRUE(net::decode_vertices_f32(ch.pose(), vertices));
      for (int v = 0; v < mr::kVertices; ++v)
        EXPECT_NEAR(glm::length(vertices[size_t(v)] - e.vertices[size_t(v)]), 0.0f, 1e-4f) << v;
    }
    ctx->TryCancel();
    (void)stream->Finish();
  }
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
