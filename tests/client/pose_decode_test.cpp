// The SDK's decoding (guff/client/pose.h): every golden vector of tests/data/wire/ through
// decode_local / decode_vertices (bit for bit), every format guffd streams for the sample soldier
// against the World's own poses (local, model = guff's LocalToModelJob, skinned vertices), the
// skinning palette against guff's own skinning, malformed input, and no allocation once warm.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "client/stream_fixture.h"
#include "guff/client/pose.h"
#include "guff/client/types.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/mesh.h"
#include "guff/wire/pose_codec.h"
#include "support/alloc_counter.h"
#include "support/test_support.h"

namespace guff::client {
namespace {

using google::protobuf::Value;
using guff::v1::PoseFormat;
using Row = std::vector<float>;

std::vector<Row> rows_of(const google::protobuf::Struct& s, const char* key) {
  std::vector<Row> rows;
  const auto it = s.fields().find(key);
  if (it == s.fields().end()) return rows;
  for (const Value& r : it->second.list_value().values()) {
    Row row;
    for (const Value& v : r.list_value().values())
      row.push_back(v.kind_case() == Value::kNumberValue ? static_cast<float>(v.number_value()) : std::nanf(""));
    rows.push_back(row);
  }
  return rows;
}

std::string from_hex(const std::string& h) {
  std::string out;
  for (size_t i = 0; i + 1 < h.size(); i += 2) out += static_cast<char>(std::stoi(h.substr(i, 2), nullptr, 16));
  return out;
}

bool same_bits(float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b); }

// Every file: a type of `count` root joints (or vertices) with the file's bind pose, the payload in
// a CharacterFrame, decoded by the SDK. Roots make POSE_MODEL_F32's model -> local the identity, so
// its decoded values are the file's bit for bit too.
TEST(ClientDecode, EveryGoldenVectorBitForBit) {
  const std::string dir = std::string(GUFF_SOURCE_DIR) + "/tests/data/wire";
  int decoded = 0, rejected = 0;
  for (const auto& file : std::filesystem::directory_iterator(dir)) {
    if (file.path().extension() != ".json") continue;
    SCOPED_TRACE(file.path().filename().string());
    google::protobuf::Struct s;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(test::read_file(file.path().string()), &s).ok());
    const auto str = [&](const char* key) { return s.fields().at(key).string_value(); };
    PoseFormat format = guff::v1::POSE_NONE;
    ASSERT_TRUE(guff::v1::PoseFormat_Parse(str("pose_format"), &format));
    const bool reject = str("expect") == "reject";
    const size_t count = static_cast<size_t>(s.fields().at("count").number_value());
    TypeInfo type;
    type.name = "vector";
    type.fps_ref = 60.0;
    if (is_vertex_format(format)) type.num_vertices = static_cast<uint32_t>(count);
    else type.parents.assign(count, -1);
    // A file's bind pose may be shorter than its pose (a joint without one): kept as it is.
    for (const Row& r : rows_of(s, "bind_local"))
      type.bind_local.push_back(Transform{Vec3(r[0], r[1], r[2]), Quat(r[6], r[3], r[4], r[5])});
    guff::v1::CharacterFrame c;
    c.set_format(format);
    c.set_pose(from_hex(str("payload_hex")));
    const std::vector<Row> want = rows_of(s, "decoded");
    DecodeStatus status = DecodeStatus::kOk;
    std::vector<Row> got;
    if (is_joint_format(format)) {
      std::vector<Transform> local(count);
      status = decode_local(type, c, local);
      for (const Transform& x : local)
        got.push_back({x.translation.x, x.translation.y, x.translation.z, x.rotation.x, x.rotation.y, x.rotation.z,
                       x.rotation.w});
    } else if (is_vertex_format(format)) {
      std::vector<Vec3> v(count);
      status = decode_vertices(type, c, v);
      // An empty payload for zero vertices is also what a type without a mesh gets: "no vertices".
      if (count == 0 && c.pose().empty() && status == DecodeStatus::kNoVertices) status = DecodeStatus::kOk;
      for (const Vec3& p : v) got.push_back({p.x, p.y, p.z});
    } else {
      PoseDecoder decoder;
      status = decoder.decode(type, c);
      EXPECT_FALSE(decoder.has_joints() || decoder.has_vertices());
    }
    if (reject) {
      EXPECT_NE(status, DecodeStatus::kOk) << "a decoder must reject this payload";
      ++rejected;
      continue;
    }
    ASSERT_EQ(status, DecodeStatus::kOk) << to_string(status);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i)
      for (size_t k = 0; k < want[i].size(); ++k)
        EXPECT_TRUE(same_bits(got[i][k], want[i][k]))
            << "row " << i << " value " << k << ": " << got[i][k] << " != " << want[i][k];
    ++decoded;
  }
  // tests/wire/golden_test.cpp pins the set of files; this only proves the loop saw them.
  EXPECT_GE(decoded, 18);
  EXPECT_GE(rejected, 14);
  std::printf("[ %d golden vectors decoded bit for bit, %d rejected ]\n", decoded, rejected);
}

// The sample soldier in every state the test drives, every format, against the World.
class SoldierFormats : public ::testing::Test {
 protected:
  void SetUp() override {
    ids = {server.spawn(Vec3(0.0f), 0.0f, "idle"), server.spawn(Vec3(500.0f, 0.0f, 0.0f), 0.7f, "patrol"),
           server.spawn(Vec3(-500.0f, 300.0f, 0.0f), -2.0f, "flee")};
    for (PoseFormat f : formats) server.add_stream(60.0, f);
    auto t = TypeTable::build(server.list_types());
    ASSERT_TRUE(t.ok()) << t.error().to_string();
    types = *t;
  }
  static constexpr PoseFormat formats[] = {guff::v1::POSE_NONE,         guff::v1::POSE_LOCAL_F32,
                                           guff::v1::POSE_MODEL_F32,    guff::v1::POSE_JOINTS_QUANTIZED,
                                           guff::v1::POSE_VERTICES_F32, guff::v1::POSE_VERTICES_Q16};
  test::LocalServer server{60.0};
  std::vector<world::CharacterId> ids;
  TypeTable types;
};

TEST_F(SoldierFormats, EveryFormatDecodesToTheWorldsPose) {
  PoseDecoder decoder;
  world::SkinScratch skin;
  std::vector<Vec3> skinned;
  std::vector<Transform> l2m;
  float worst_rotation = 0.0f, worst_model_f32 = 0.0f;
  int checked = 0;
  for (int tick = 0; tick < 150; ++tick) {
    server.tick();
    for (size_t s = 0; s < std::size(formats); ++s) {
      ASSERT_TRUE(server.got(s));
      for (const guff::v1::CharacterFrame& c : server.frame(s).characters()) {
        const world::CharacterView v = server.world().view(c.id());
        ASSERT_NE(v.type, nullptr);
        const TypeInfo& type = *types.at(c.type_index());
        ASSERT_EQ(decoder.decode(types, c), DecodeStatus::kOk) << net::heading_of(v.world.rotation);
        const Transform w = world_transform(c);
        EXPECT_LT(glm::length(w.translation - v.world.translation), 1e-6f);
        EXPECT_LT(rotation_angle_between(w.rotation, v.world.rotation), 1e-5f);
        ++checked;
        switch (formats[s]) {
          case guff::v1::POSE_LOCAL_F32:
          case guff::v1::POSE_MODEL_F32:
          case guff::v1::POSE_JOINTS_QUANTIZED: {
            ASSERT_TRUE(decoder.has_joints());
            // Model space from the decoded local pose is guff's own LocalToModelJob of it.
            l2m.resize(type.num_joints());
            LocalToModelJob job;
            job.skeleton = &v.type->skeleton();
            job.local = decoder.local();
            job.model = l2m;
            ASSERT_TRUE(job.run());
            // (POSE_MODEL_F32's model() is the payload itself, its local() converted from it: the
            // round trip rounds.)
            const bool model_f32 = formats[s] == guff::v1::POSE_MODEL_F32;
            for (size_t j = 0; j < l2m.size(); ++j) {
              if (model_f32) {
                EXPECT_LT(glm::length(decoder.model()[j].translation - l2m[j].translation), 5e-4f) << j;
                EXPECT_LT(rotation_angle_between(decoder.model()[j].rotation, l2m[j].rotation), 2e-5f) << j;
              } else {
                EXPECT_EQ(decoder.model()[j].translation, l2m[j].translation) << j;
                EXPECT_EQ(decoder.model()[j].rotation, l2m[j].rotation) << j;
              }
            }
            for (size_t j = 0; j < type.num_joints(); ++j) {
              const Transform& got = decoder.local()[j];
              const Transform& want = v.local[j];
              if (formats[s] == guff::v1::POSE_LOCAL_F32) {  // exact, bits copied
                EXPECT_EQ(got.translation, want.translation) << j;
                EXPECT_EQ(got.rotation, want.rotation) << j;
                EXPECT_EQ(decoder.model()[j].translation, v.model[j].translation) << j;
              } else if (formats[s] == guff::v1::POSE_MODEL_F32) {  // model -> local in float32
                const float angle = rotation_angle_between(got.rotation, want.rotation);
                worst_model_f32 = std::max(worst_model_f32, angle);
                EXPECT_LT(angle, 2e-5f) << j;
                EXPECT_LT(glm::length(got.translation - want.translation), 1e-4f) << j;
                EXPECT_EQ(decoder.model()[j].translation, v.model[j].translation) << j;
              } else {
                const float angle = rotation_angle_between(got.rotation, want.rotation);
                worst_rotation = std::max(worst_rotation, angle);
                EXPECT_LE(angle, net::kMaxRotationError) << j;
              }
            }
            break;
          }
          case guff::v1::POSE_VERTICES_F32:
          case guff::v1::POSE_VERTICES_Q16: {
            ASSERT_TRUE(decoder.has_vertices());
            skinned.resize(type.num_vertices);
            ASSERT_TRUE(server.world().skin(c.id(), 0.0, skinned, skin));
            Aabb box;
            for (const Vec3& p : skinned) box.add(p);
            for (size_t i = 0; i < skinned.size(); ++i)
              for (int k = 0; k < 3; ++k) {
                const double e = std::fabs(double(decoder.vertices()[i][k]) - double(skinned[i][k]));
                if (formats[s] == guff::v1::POSE_VERTICES_F32) EXPECT_EQ(e, 0.0) << i;
                else EXPECT_LE(e, net::vertex_q16_error_bound(box.min[k], box.max[k])) << i;
              }
            break;
          }
          default: EXPECT_FALSE(decoder.has_joints() || decoder.has_vertices());
        }
      }
    }
  }
  EXPECT_EQ(checked, 150 * 6 * 3);
  std::printf("[ soldier: quantized local rotation max %.5f rad (bound %.5f); model f32 -> local max %.2g rad ]\n",
              double(worst_rotation), double(net::kMaxRotationError), double(worst_model_f32));
}

// palette[j] = model[j] * inverse_bind[j] skins the bind pose into guff's own skinning (SkinJob,
// Doom's per-weight formula): an influence at offset o of joint j lies at bind_model[j] * o in the
// bind pose, and palette[j] takes it to model[j] * o.
TEST_F(SoldierFormats, PaletteSkinsLikeGuffsSkinJob) {
  for (int tick = 0; tick < 40; ++tick) server.tick();
  const guff::v1::CharacterFrame& c = server.frame(1).characters(1);  // POSE_LOCAL_F32, the patrol
  PoseDecoder decoder;
  ASSERT_EQ(decoder.decode(types, c), DecodeStatus::kOk);
  const TypeInfo& type = *types.at(c.type_index());
  const Mesh& mesh = *server.world().view(c.id()).type->mesh();
  std::vector<JointMatrix> scratch(type.num_joints());
  std::vector<Vec3> want(size_t(mesh.num_vertices()));
  SkinJob job;
  job.mesh = &mesh;
  job.model = decoder.model();
  job.palette = scratch;
  job.positions = want;
  ASSERT_TRUE(job.run());
  const std::span<const Mat3x4> p3 = decoder.palette_3x4();
  const std::span<const Mat4> p4 = decoder.palette_4x4();
  ASSERT_EQ(p3.size(), type.num_joints());
  float worst = 0.0f;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    Vec3 a(0.0f), b(0.0f);
    for (uint32_t i = mesh.influence_offsets()[size_t(v)]; i < mesh.influence_offsets()[size_t(v) + 1]; ++i) {
      const SkinInfluence& in = mesh.influences()[i];
      const Transform& bind = type.bind_model[size_t(in.joint)];
      const float bias = in.weighted_offset.w;
      const Vec3 p =
          bias * bind.translation + rotate(bind.rotation, Vec3(in.weighted_offset));  // bias * bind-pose point
      const float* m = p3[size_t(in.joint)].m;                                        // row-major 3x4
      a += Vec3(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3] * bias, m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7] * bias,
                m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11] * bias);
      const float* n = p4[size_t(in.joint)].m;  // column-major 4x4
      b +=
          Vec3(n[0] * p.x + n[4] * p.y + n[8] * p.z + n[12] * bias, n[1] * p.x + n[5] * p.y + n[9] * p.z + n[13] * bias,
               n[2] * p.x + n[6] * p.y + n[10] * p.z + n[14] * bias);
    }
    worst = std::max(worst, glm::length(a - want[size_t(v)]));
    EXPECT_LT(glm::length(a - want[size_t(v)]), 2e-4f) << v;
    EXPECT_EQ(a, b) << v;  // the same matrix in two layouts
  }
  for (const Mat4& m : p4) {
    EXPECT_EQ(m.m[3] + m.m[7] + m.m[11], 0.0f);
    EXPECT_EQ(m.m[15], 1.0f);
  }
  std::printf("[ palette skinning vs SkinJob: max %.3g units over %d vertices ]\n", double(worst), mesh.num_vertices());
}

TEST_F(SoldierFormats, MalformedPosesAreRejectedWithoutReadingPastThem) {
  server.tick();
  PoseDecoder decoder;
  for (size_t s = 1; s < std::size(formats); ++s) {
    guff::v1::CharacterFrame c = server.frame(s).characters(0);
    SCOPED_TRACE(guff::v1::PoseFormat_Name(c.format()));
    const std::string pose = c.pose();
    ASSERT_EQ(decoder.decode(types, c), DecodeStatus::kOk);
    // Every truncation, and one byte too many. (Under ASan a read past the payload would fail here.)
    for (size_t n = 0; n < pose.size(); ++n) {
      c.set_pose(pose.substr(0, n));
      EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kMalformed) << n << " of " << pose.size() << " bytes";
      EXPECT_FALSE(decoder.has_joints() || decoder.has_vertices());
      EXPECT_TRUE(decoder.local().empty() && decoder.vertices().empty() && decoder.palette_3x4().empty());
    }
    c.set_pose(pose + '\0');
    EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kMalformed);
    // The wrong kind: a joint format has no vertices and the other way round.
    c.set_pose(pose);
    const TypeInfo& type = *types.at(0);
    std::vector<Transform> local(type.num_joints());
    std::vector<Vec3> vertices(type.num_vertices);
    if (is_joint_format(c.format())) EXPECT_EQ(decode_vertices(type, c, vertices), DecodeStatus::kNoVertices);
    else EXPECT_EQ(decode_local(type, c, local), DecodeStatus::kNoJoints);
    // Spans of the wrong size.
    std::vector<Transform> short_local(type.num_joints() - 1);
    std::vector<Vec3> long_vertices(type.num_vertices + 1);
    EXPECT_EQ(decode_local(type, c, short_local), DecodeStatus::kBadBuffer);
    EXPECT_EQ(decode_vertices(type, c, long_vertices), DecodeStatus::kBadBuffer);
  }
  guff::v1::CharacterFrame c = server.frame(1).characters(0);
  c.set_type_index(1);  // the server has one type
  EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kUnknownType);
  EXPECT_EQ(decoder.type(), nullptr);
  c.set_type_index(0);
  c.set_format(static_cast<PoseFormat>(99));
  EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kUnknownFormat);
  // A NaN in a float pose: finite on the wire is guff's promise; the SDK checks it.
  c.set_format(guff::v1::POSE_LOCAL_F32);
  std::string pose = c.pose();
  const float nan = std::nanf("");
  std::memcpy(pose.data() + 12, &nan, 4);
  c.set_pose(pose);
  EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kNonFinite);
  c.set_format(guff::v1::POSE_MODEL_F32);
  EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kNonFinite);
  c.set_format(guff::v1::POSE_NONE);
  EXPECT_EQ(decoder.decode(types, c), DecodeStatus::kMalformed);  // POSE_NONE with bytes
  for (DecodeStatus s :
       {DecodeStatus::kOk, DecodeStatus::kUnknownType, DecodeStatus::kNoJoints, DecodeStatus::kNoVertices,
        DecodeStatus::kMalformed, DecodeStatus::kNonFinite, DecodeStatus::kUnknownFormat, DecodeStatus::kBadBuffer})
    EXPECT_STRNE(to_string(s), "unknown decode status");
}

TEST_F(SoldierFormats, ModelAndLocalConvertBothWays) {
  server.tick();
  PoseDecoder decoder;
  ASSERT_EQ(decoder.decode(types, server.frame(1).characters(2)), DecodeStatus::kOk);
  const TypeInfo& type = *types.at(0);
  std::vector<Transform> model(decoder.model().begin(), decoder.model().end()), local(model.size());
  ASSERT_TRUE(model_to_local(type.parents, model, local));
  for (size_t j = 0; j < local.size(); ++j) {
    EXPECT_LT(glm::length(local[j].translation - decoder.local()[j].translation), 1e-4f);
    EXPECT_LT(rotation_angle_between(local[j].rotation, decoder.local()[j].rotation), 2e-5f);
  }
  // In place.
  ASSERT_TRUE(model_to_local(type.parents, model, model));
  for (size_t j = 0; j < local.size(); ++j) EXPECT_EQ(model[j].translation, local[j].translation);
  // Sizes and parents are checked.
  std::vector<int> bad = type.parents;
  bad[3] = 3;
  EXPECT_FALSE(local_to_model(bad, local, model));
  EXPECT_FALSE(local_to_model(type.parents, local, std::span<Transform>(model).first(2)));
  EXPECT_FALSE(model_to_local(type.parents, std::span<const Transform>(local).first(2), model));
  std::vector<Mat3x4> palette(2);
  EXPECT_FALSE(skinning_palette(model, type.inverse_bind, palette));
  // The bind pose's palette is the identity.
  std::vector<Mat4> identity(type.num_joints());
  ASSERT_TRUE(skinning_palette(type.bind_model, type.inverse_bind, identity));
  for (const Mat4& m : identity)
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(m.m[k], k % 5 == 0 ? 1.0f : 0.0f, k >= 12 ? 2e-4f : 2e-5f) << k;
}

TEST_F(SoldierFormats, DecodingAllocatesNothingOnceWarm) {
  PoseDecoder decoder;
  for (int tick = 0; tick < 3; ++tick) {  // warm-up: the buffers reach the type's sizes
    server.tick();
    for (size_t s = 0; s < std::size(formats); ++s)
      for (const auto& c : server.frame(s).characters()) {
        ASSERT_EQ(decoder.decode(types, c), DecodeStatus::kOk);
        (void)decoder.palette_3x4();
        (void)decoder.palette_4x4();
      }
  }
  size_t allocations = 0;
  for (int tick = 0; tick < 60; ++tick) {
    server.tick();  // not counted: the World and the publisher have their own tests
    test::AllocationCounter counter;
    for (size_t s = 0; s < std::size(formats); ++s)
      for (const auto& c : server.frame(s).characters()) {
        ASSERT_EQ(decoder.decode(types, c), DecodeStatus::kOk);
        (void)decoder.palette_3x4();
        (void)decoder.palette_4x4();
      }
    allocations += counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  // Control: a fresh decoder allocates its buffers, and the counter sees it.
  test::AllocationCounter counter;
  PoseDecoder fresh;
  ASSERT_EQ(fresh.decode(types, server.frame(1).characters(0)), DecodeStatus::kOk);
  EXPECT_GT(counter.count(), 0u);
}

}  // namespace
}  // namespace guff::client
