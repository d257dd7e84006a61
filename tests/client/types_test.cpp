// guff::client::TypeTable (guff/client/types.h): built from the ListTypes reply guffd sends for the
// sample soldier it matches the World's skeleton; each malformed field fails with an error naming
// the type and the field; the matrix layouts are what the header says.
#include <gtest/gtest.h>

#include <glm/gtc/type_ptr.hpp>
#include <string>

#include "client/stream_fixture.h"
#include "guff/client/types.h"
#include "guff/rig/skeleton.h"

namespace guff::client {
namespace {

guff::v1::ListTypesReply soldier_reply() {
  test::LocalServer server(60.0);
  return server.list_types();
}

TEST(ClientTypes, TheSoldierMatchesTheWorldsSkeleton) {
  const guff::v1::ListTypesReply reply = soldier_reply();
  auto table = TypeTable::build(reply);
  ASSERT_TRUE(table.ok()) << table.error().to_string();
  ASSERT_EQ(table->size(), 1u);
  const TypeInfo* t = table->find("soldier");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t, table->at(0));
  EXPECT_EQ(table->at(1), nullptr);
  EXPECT_EQ(table->find("nobody"), nullptr);
  const Skeleton& sk = test::soldier_type()->skeleton();
  ASSERT_EQ(t->num_joints(), size_t(sk.num_joints()));
  EXPECT_EQ(table->max_joints(), t->num_joints());
  EXPECT_EQ(table->max_vertices(), t->num_vertices);
  EXPECT_GT(t->num_vertices, 0u);
  EXPECT_EQ(t->fps_ref, 60.0);
  for (size_t j = 0; j < t->num_joints(); ++j) {
    EXPECT_EQ(t->joint_names[j], sk.names()[j]);
    EXPECT_EQ(t->parents[j], sk.parents()[j]);
    EXPECT_EQ(t->joint(t->joint_names[j]), int(j));
    EXPECT_EQ(t->bind_local[j].translation, sk.bind_local()[j].translation);
    // Composed from bind_local, the model-space bind pose is the md5mesh's to float rounding.
    EXPECT_LT(glm::length(t->bind_model[j].translation - sk.bind_model()[j].translation), 1e-4f) << j;
    EXPECT_LT(rotation_angle_between(t->bind_model[j].rotation, sk.bind_model()[j].rotation), 1e-5f) << j;
    const Transform id = compose(t->bind_model[j], t->inverse_bind[j]);
    EXPECT_LT(glm::length(id.translation), 3e-4f);  // float rounding at ~70 units from the origin
    EXPECT_LT(rotation_angle_between(id.rotation, Quat(1.0f, 0.0f, 0.0f, 0.0f)), 1e-5f);
    const Mat3x4 m = to_mat3x4(t->inverse_bind[j]);
    for (int k = 0; k < 12; ++k) EXPECT_EQ(m.m[k], t->inverse_bind_3x4[j].m[k]);
  }
  EXPECT_EQ(t->state("idle"), 0);
  EXPECT_EQ(t->state_name(t->state("patrol")), "patrol");
  EXPECT_EQ(t->sequence_name(t->sequence("walk")), "walk");
  EXPECT_EQ(t->sequence_name(-1), "");
  EXPECT_EQ(t->state_name(1000), "");
  EXPECT_EQ(t->event("shot"), 5);  // the 7 built-in events first: done lost near safe detect shot death
  EXPECT_EQ(t->joint("no such joint"), -1);
}

// Each broken field, one at a time: the error names the type (index and name) and the field.
TEST(ClientTypes, MalformedTypesFailNamingTypeAndField) {
  const guff::v1::ListTypesReply good = soldier_reply();
  struct Case {
    const char* expect;
    void (*breakit)(guff::v1::CharacterTypeInfo&);
  };
  const Case cases[] = {
      {"parents has", [](guff::v1::CharacterTypeInfo& t) { t.mutable_parents()->RemoveLast(); }},
      {"parents[3] = 3 does not precede joint 3", [](guff::v1::CharacterTypeInfo& t) { t.set_parents(3, 3); }},
      {"parents[2] = -2", [](guff::v1::CharacterTypeInfo& t) { t.set_parents(2, -2); }},
      {"bind_local has", [](guff::v1::CharacterTypeInfo& t) { t.mutable_bind_local()->RemoveLast(); }},
      {"bind_local[14..20] (joint 2", [](guff::v1::CharacterTypeInfo& t) { t.set_bind_local(15, NAN); }},
      {"the rotation's length", [](guff::v1::CharacterTypeInfo& t) { t.set_bind_local(20, 3.0f); }},
      {"fps_ref", [](guff::v1::CharacterTypeInfo& t) { t.set_fps_ref(0.0); }},
  };
  for (const Case& c : cases) {
    guff::v1::ListTypesReply reply = good;
    *reply.add_types() = good.types(0);
    reply.mutable_types(1)->set_name("second");
    c.breakit(*reply.mutable_types(1));
    auto table = TypeTable::build(reply);
    ASSERT_FALSE(table.ok()) << c.expect;
    const std::string message = table.error().to_string();
    EXPECT_NE(message.find("ListTypes: type 1 \"second\": "), std::string::npos) << message;
    EXPECT_NE(message.find(c.expect), std::string::npos) << message;
  }
  guff::v1::ListTypesReply twice = good;
  *twice.add_types() = good.types(0);
  auto table = TypeTable::build(twice);
  ASSERT_FALSE(table.ok());
  EXPECT_NE(table.error().message.find("type 1 \"soldier\": the name is also type 0's"), std::string::npos)
      << table.error().to_string();
  // No types at all is a valid (empty) table; so is a type without joints.
  EXPECT_TRUE(TypeTable::build(guff::v1::ListTypesReply{}).ok());
  guff::v1::ListTypesReply empty_type;
  empty_type.add_types()->set_fps_ref(30.0);
  EXPECT_TRUE(TypeTable::build(empty_type).ok());
}

TEST(ClientTypes, MatrixLayoutsAreRowMajor3x4AndColumnMajor4x4) {
  const Transform x{Vec3(1.0f, -2.0f, 3.5f), glm::normalize(Quat(0.9f, 0.1f, -0.3f, 0.2f))};
  const Mat3x4 a = to_mat3x4(x);
  const Mat4 b = to_mat4(x);
  const glm::mat4 g = glm::make_mat4(b.m);  // glm reads column-major
  for (const Vec3& p : {Vec3(0.0f), Vec3(1.0f, 2.0f, 3.0f), Vec3(-4.0f, 0.5f, 7.0f)}) {
    const Vec3 want = transform_point(x, p);
    const Vec3 row_major(a.m[0] * p.x + a.m[1] * p.y + a.m[2] * p.z + a.m[3],
                         a.m[4] * p.x + a.m[5] * p.y + a.m[6] * p.z + a.m[7],
                         a.m[8] * p.x + a.m[9] * p.y + a.m[10] * p.z + a.m[11]);
    EXPECT_LT(glm::length(row_major - want), 1e-5f);
    EXPECT_LT(glm::length(Vec3(g * Vec4(p, 1.0f)) - want), 1e-5f);
  }
  EXPECT_EQ(b.m[12], 1.0f);
  EXPECT_EQ(b.m[13], -2.0f);
  EXPECT_EQ(b.m[14], 3.5f);
  EXPECT_EQ(b.m[15], 1.0f);
  EXPECT_EQ(a.m[3], 1.0f);
  EXPECT_EQ(a.m[7], -2.0f);
  EXPECT_EQ(a.m[11], 3.5f);
}

}  // namespace
}  // namespace guff::client
