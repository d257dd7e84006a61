// GetTypeAssets against the real guffd (docs/wire-format.md "Type assets"): the soldier's reply
// (counts and byte lengths, the same bytes as a local conversion, its size), the content hash
// (stable across server runs, if_hash), errors (unknown type, no token), the client SDK's checks of
// malformed replies, and the point of it all: the assets skinned with the streamed model joints
// give the streamed vertices (POSE_VERTICES_F32, POSE_VERTICES_Q16) within max_conversion_error.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>

#include "guff/client/assets.h"
#include "guff/config/character_type.h"
#include "guff/jobs/jobs.h"
#include "guff/rig/clip.h"
#include "guff/rig/linear_skin.h"
#include "guff/sample/soldier.h"
#include "guff/wire/pose_codec.h"
#include "net/net_support.h"
#include "support/alloc_counter.h"
#include "type_assets.h"

namespace guff::test {
namespace {

// docs/wire-format.md "Content hash" as a reader of the specification implements it: the canonical
// stream written out as bytes first, then FNV-1a 64 over them (independent of guff::wire's hasher).
uint64_t spec_hash(const guff::v1::TypeAssets& a) {
  std::string bytes = "guff.type-assets.v1";
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<char>(v >> (8 * i)));
  };
  auto f32 = [&](float f) {
    uint32_t v;
    std::memcpy(&v, &f, 4);
    u32(v);
  };
  auto str = [&](const std::string& s) {
    u32(static_cast<uint32_t>(s.size()));
    bytes += s;
  };
  str(a.type());
  u32(a.num_joints());
  u32(a.num_vertices());
  u32(static_cast<uint32_t>(a.inverse_bind_size()));
  for (float f : a.inverse_bind()) f32(f);
  f32(a.max_conversion_error());
  str(a.error_measured_over());
  u32(static_cast<uint32_t>(a.sections_size()));
  for (const auto& s : a.sections()) {
    str(s.shader());
    str(s.name());
    u32(s.first_vertex());
    u32(s.num_vertices());
    u32(s.num_triangles());
    str(s.positions());
    str(s.normals());
    str(s.uvs());
    str(s.triangles());
    str(s.joints());
    str(s.weights());
  }
  uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char b : bytes) h = (h ^ b) * 0x100000001b3ull;
  return h;
}

client::Connection connect(const Guffd& server, const std::string& token = "") {
  client::ConnectOptions o;
  o.address = server.address();
  o.token = token;
  auto c = client::Connection::open(o);
  EXPECT_TRUE(c.ok());
  return std::move(*c);
}

grpc::Status get_assets(const Guffd& server, const std::string& type, guff::v1::TypeAssets* reply,
                        const uint64_t* if_hash = nullptr, const std::string& token = "") {
  guff::v1::GetTypeAssetsRequest req;
  req.set_type(type);
  if (if_hash != nullptr) req.set_if_hash(*if_hash);
  return server.stub()->GetTypeAssets(context(10, token).get(), req, reply);
}

std::shared_ptr<const world::CharacterType> soldier_type() {
  static const auto type = [] {
    auto t = config::sample_character_type(sample::make_soldier());
    EXPECT_TRUE(t.ok());
    return *t;
  }();
  return type;
}

TEST(TypeAssets, SoldierReplyCountsLengthsAndBytesMatchALocalConversion) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  guff::v1::ListTypesReply types;
  ASSERT_TRUE(server.stub()->ListTypes(context().get(), {}, &types).ok());
  guff::v1::TypeAssets reply;
  ASSERT_TRUE(get_assets(server, "soldier", &reply).ok());
  const guff::v1::CharacterTypeInfo& info = types.types(0);
  EXPECT_EQ(reply.type(), "soldier");
  EXPECT_FALSE(reply.unchanged());
  EXPECT_EQ(reply.num_joints(), static_cast<uint32_t>(info.joint_names_size()));
  EXPECT_EQ(reply.num_vertices(), info.num_vertices());
  EXPECT_EQ(reply.inverse_bind_size(), 12 * info.joint_names_size());
  // Byte lengths against the counts, by hand (the layout the documentation gives).
  uint32_t vertices = 0, triangles = 0;
  for (const auto& s : reply.sections()) {
    EXPECT_EQ(s.first_vertex(), vertices);
    EXPECT_EQ(s.positions().size(), 12u * s.num_vertices());
    EXPECT_EQ(s.normals().size(), 12u * s.num_vertices());
    EXPECT_EQ(s.uvs().size(), 8u * s.num_vertices());
    EXPECT_EQ(s.triangles().size(), 12u * s.num_triangles());
    EXPECT_EQ(s.joints().size(), 8u * s.num_vertices());
    EXPECT_EQ(s.weights().size(), 16u * s.num_vertices());
    vertices += s.num_vertices();
    triangles += s.num_triangles();
  }
  EXPECT_EQ(vertices, 4772u);
  EXPECT_EQ(triangles, 8732u);
  EXPECT_EQ(reply.sections_size(), 5);
  EXPECT_GT(reply.max_conversion_error(), 0.0f);
  EXPECT_LT(reply.max_conversion_error(), 1e-3f);  // the soldier's weights agree: float rounding only
  EXPECT_NE(reply.error_measured_over().find("every keyframe of every clip"), std::string::npos);

  // The same bytes as this process converts (deterministic), hence the same hash.
  const guff::v1::TypeAssets local = server::build_type_assets(*soldier_type());
  EXPECT_EQ(local.SerializeAsString(), reply.SerializeAsString());
  EXPECT_EQ(wire::type_assets_hash(reply), reply.content_hash());
  EXPECT_EQ(spec_hash(reply), reply.content_hash());  // the specification, read independently below

  // Decoded by the SDK: the conversion's arrays, exactly.
  auto assets = fetch_type_assets(connect(server), "soldier");
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();
  auto skin = make_linear_skin(*soldier_type()->mesh(), soldier_type()->skeleton());
  ASSERT_TRUE(skin.ok());
  ASSERT_EQ(assets->sections.size(), 5u);
  const Mesh& mesh = *soldier_type()->mesh();
  for (size_t si = 0; si < assets->sections.size(); ++si) {
    const client::AssetSection& s = assets->sections[si];
    const MeshSection& m = mesh.sections()[si];
    EXPECT_EQ(s.shader, m.shader);
    EXPECT_EQ(s.name, m.name);
    for (size_t i = 0; i < s.positions.size(); ++i) {
      const size_t v = s.first_vertex + i;
      ASSERT_EQ(s.positions[i], skin->positions[v]) << v;
      ASSERT_EQ(s.normals[i], skin->normals[v]) << v;
      ASSERT_EQ(s.uvs[i], mesh.uvs()[v]) << v;
      ASSERT_EQ(s.joints[i], skin->joints[v]) << v;
      ASSERT_EQ(s.weights[i], skin->weights[v]) << v;
    }
    for (size_t t = 0; t < s.triangles.size(); ++t)
      for (size_t c = 0; c < 3; ++c)
        ASSERT_EQ(s.triangles[t][c] + s.first_vertex, mesh.triangles()[size_t(m.first_triangle) + t][c]);
  }
  for (size_t j = 0; j < skin->inverse_bind.size(); ++j)
    EXPECT_EQ(std::memcmp(assets->inverse_bind[j].m, skin->inverse_bind[j].m, sizeof(float) * 12), 0) << j;

  // What the hash costs (information for the documentation, not asserted: wall clock).
  const auto t0 = std::chrono::steady_clock::now();
  uint64_t sink = 0;
  for (int i = 0; i < 20; ++i) sink ^= client::type_assets_hash(reply);
  const double hash_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 20;
  EXPECT_EQ(sink, 0u);  // an even number of equal hashes

  const size_t bytes = reply.ByteSizeLong();
  std::printf(
      "[ GetTypeAssets soldier: %zu bytes (%d sections, %u vertices, %u triangles, %u joints); "
      "max_conversion_error %.3g over %s; content_hash %016llx, %.2f ms to hash ]\n",
      bytes, reply.sections_size(), vertices, triangles, reply.num_joints(), double(reply.max_conversion_error()),
      reply.error_measured_over().c_str(), static_cast<unsigned long long>(reply.content_hash()), hash_ms);
  RecordProperty("soldier_type_assets_bytes", static_cast<int>(bytes));
}

TEST(TypeAssets, HashIsStableAcrossServerRunsAndIfHashAnswersUnchanged) {
  uint64_t hashes[2] = {0, 0};
  for (uint64_t& h : hashes) {
    Guffd server({});
    ASSERT_GT(server.port(), 0);
    guff::v1::TypeAssets reply;
    ASSERT_TRUE(get_assets(server, "soldier", &reply).ok());
    h = reply.content_hash();
    EXPECT_EQ(server.stop(), 0);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_NE(hashes[0], 0u);

  Guffd server({});
  ASSERT_GT(server.port(), 0);
  guff::v1::TypeAssets unchanged;
  ASSERT_TRUE(get_assets(server, "soldier", &unchanged, &hashes[0]).ok());
  EXPECT_TRUE(unchanged.unchanged());
  EXPECT_EQ(unchanged.content_hash(), hashes[0]);
  EXPECT_EQ(unchanged.type(), "soldier");
  EXPECT_EQ(unchanged.sections_size(), 0);
  EXPECT_EQ(unchanged.inverse_bind_size(), 0);
  EXPECT_LT(unchanged.ByteSizeLong(), 32u);
  // Another hash (0 included: presence, not value, asks the question) gets everything.
  for (uint64_t other : {hashes[0] ^ 1u, uint64_t{0}}) {
    guff::v1::TypeAssets full;
    ASSERT_TRUE(get_assets(server, "soldier", &full, &other).ok());
    EXPECT_FALSE(full.unchanged());
    EXPECT_EQ(full.content_hash(), hashes[0]);
    EXPECT_EQ(full.sections_size(), 5);
  }
  // The SDK's cache: an empty one is filled, a current one is left alone, a stale one replaced.
  const client::Connection c = connect(server);
  client::TypeAssets cache;
  auto r = refresh_type_assets(c, "soldier", cache);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(*r);
  EXPECT_EQ(cache.content_hash, hashes[0]);
  r = refresh_type_assets(c, "soldier", cache);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_FALSE(*r);
  EXPECT_EQ(cache.sections.size(), 5u);
  cache.content_hash ^= 0xffu;
  r = refresh_type_assets(c, "soldier", cache);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_TRUE(*r);
  EXPECT_EQ(cache.content_hash, hashes[0]);
}

TEST(TypeAssets, UnknownTypeIsNotFoundWithASuggestionAndBadNamesAreInvalid) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  guff::v1::TypeAssets reply;
  grpc::Status s = get_assets(server, "soldeir", &reply);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "no character type 'soldeir' (did you mean \"soldier\"?)");
  s = get_assets(server, "zombie", &reply);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "no character type 'zombie'");
  EXPECT_EQ(get_assets(server, "", &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(get_assets(server, std::string(129, 'x'), &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  auto fetched = fetch_type_assets(connect(server), "soldeir");
  ASSERT_FALSE(fetched.ok());
  EXPECT_NE(fetched.error().message.find("NOT_FOUND"), std::string::npos) << fetched.error().message;
  EXPECT_NE(fetched.error().message.find("did you mean \"soldier\""), std::string::npos) << fetched.error().message;
}

TEST(TypeAssets, TokensAreRequiredLikeListTypes) {
  const std::string dir = temp_dir("assets-auth");
  { std::ofstream(dir + "/tokens") << "alice-secret\n"; }
  Guffd server({"--token-file", dir + "/tokens"});
  ASSERT_GT(server.port(), 0);
  guff::v1::TypeAssets reply;
  EXPECT_EQ(get_assets(server, "soldier", &reply).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(get_assets(server, "soldier", &reply, nullptr, "wrong").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  // Unauthenticated callers learn nothing, not even whether a type exists.
  EXPECT_EQ(get_assets(server, "soldeir", &reply).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(get_assets(server, "soldier", &reply, nullptr, "alice-secret").ok());
  EXPECT_EQ(reply.sections_size(), 5);
  auto fetched = fetch_type_assets(connect(server), "soldier");
  ASSERT_FALSE(fetched.ok());
  EXPECT_NE(fetched.error().message.find("UNAUTHENTICATED"), std::string::npos) << fetched.error().message;
  EXPECT_TRUE(fetch_type_assets(connect(server, "alice-secret"), "soldier").ok());
}

// The SDK rejects a malformed reply, saying what is wrong (the server's own reply, damaged).
TEST(TypeAssets, ClientRejectsMalformedReplies) {
  const guff::v1::TypeAssets good = server::build_type_assets(*soldier_type());
  ASSERT_TRUE(client::decode_type_assets(good).ok());
  auto rejected = [&](auto damage, const std::string& says) {
    guff::v1::TypeAssets bad = good;
    damage(bad);
    auto r = client::decode_type_assets(bad);
    if (r.ok()) return ::testing::AssertionFailure() << "accepted (expected: " << says << ")";
    if (r.error().message.find(says) == std::string::npos)
      return ::testing::AssertionFailure() << "message \"" << r.error().message << "\" lacks \"" << says << "\"";
    return ::testing::AssertionSuccess();
  };
  using A = guff::v1::TypeAssets;
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(1)->mutable_positions()->pop_back(); },
                       "section 1 (\"models/guff/soldier/head\"): positions: 5651 bytes, expected 12 x 471 = 5652"));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(0)->mutable_weights()->append("abcd"); }, "weights: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(2)->set_num_triangles(1); }, "triangles: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(0)->mutable_joints()->resize(8); }, "joints: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(0)->mutable_uvs()->clear(); }, "uvs: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(0)->mutable_normals()->append("x"); }, "normals: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_inverse_bind()->RemoveLast(); }, "inverse_bind: "));
  EXPECT_TRUE(rejected([](A& a) { a.mutable_sections(1)->set_first_vertex(0); }, "first_vertex 0, expected"));
  EXPECT_TRUE(rejected([](A& a) { a.set_num_vertices(a.num_vertices() + 1); }, "num_vertices"));
  EXPECT_TRUE(rejected([](A& a) { (*a.mutable_sections(0)->mutable_joints())[0] = char(0xff); }, "joint 255 of 77"));
  EXPECT_TRUE(rejected([](A& a) { (*a.mutable_sections(0)->mutable_triangles())[3] = char(0x7f); }, "triangle 0"));
  EXPECT_TRUE(rejected([](A& a) { (*a.mutable_sections(3)->mutable_positions())[5] ^= 1; }, "content_hash"));
  EXPECT_TRUE(rejected([](A& a) { a.set_error_measured_over("x"); }, "content_hash"));
  EXPECT_TRUE(rejected([](A& a) { a.set_unchanged(true); }, "unchanged"));
  EXPECT_TRUE(rejected([](A& a) { a.clear_type(); }, "no type name"));
}

// skin_vertices: the runtime's LBS (LinearSkinJob) to float rounding, without allocating, and
// nothing written when the spans are short.
TEST(TypeAssets, SkinVerticesMatchesTheRuntimeAndAllocatesNothing) {
  auto assets = client::decode_type_assets(server::build_type_assets(*soldier_type()));
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();
  const auto type = soldier_type();
  auto skin = make_linear_skin(*type->mesh(), type->skeleton());
  ASSERT_TRUE(skin.ok());
  // A posed skeleton: the walk's keyframe 5.
  const Clip& walk = type->sequences()[size_t(type->find_sequence("walk"))].clip();
  std::vector<Transform> model(size_t(type->num_joints()));
  LocalToModelJob l2m;
  l2m.skeleton = &type->skeleton();
  l2m.local = walk.keyframe(5);
  l2m.model = model;
  ASSERT_TRUE(l2m.run());
  std::vector<Vec3> got(size_t(assets->num_vertices), Vec3(-1.0f)), want(got.size());
  std::vector<Mat3x4> palette(model.size());
  LinearSkinJob job;
  job.skin = &*skin;
  job.model = model;
  job.palette = palette;
  job.positions = want;
  ASSERT_TRUE(job.run());
  {
    AllocationCounter counter;
    ASSERT_TRUE(client::skin_vertices(*assets, model, got));
    EXPECT_EQ(counter.count(), 0u);
  }
  for (size_t v = 0; v < got.size(); ++v) ASSERT_LE(glm::length(got[v] - want[v]), 1e-4f) << v;
  EXPECT_NE(got, skin->positions);  // posed, not the bind pose
  std::vector<Vec3> untouched(got.size(), Vec3(7.0f));
  EXPECT_FALSE(client::skin_vertices(*assets, std::span<const Transform>(model).first(10), untouched));
  EXPECT_FALSE(client::skin_vertices(*assets, model, std::span<Vec3>(untouched).first(untouched.size() - 1)));
  for (const Vec3& p : untouched) ASSERT_EQ(p, Vec3(7.0f));
  AllocationCounter control;
  std::vector<int> v(10);
  asm volatile("" : : "g"(v.data()) : "memory");
  EXPECT_GE(control.count(), 1u);
}

// ---- the vertex streams ---------------------------------------------------------------------

struct Received {
  std::map<uint64_t, guff::v1::Frame> by_tick;
};

TEST(TypeAssets, AssetsSkinnedWithStreamedJointsGiveTheStreamedVertices) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  std::vector<uint32_t> ids;
  for (const char* state : {"patrol", "attack", "flee", "death", "alert"}) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.set_state(state);
    req.mutable_position()->set_x(static_cast<float>(ids.size()) * 200.0f);
    guff::v1::SpawnReply reply;
    ASSERT_TRUE(stub->Spawn(context().get(), req, &reply).ok()) << state;
    ids.push_back(reply.id());
  }
  auto assets = fetch_type_assets(connect(server), "soldier");
  ASSERT_TRUE(assets.ok()) << assets.error().to_string();

  // One stream per format (a stream has one format), all at 30 fps on the 60 Hz tick: their
  // frames fall on the same ticks, where each character is sampled at the same clock.
  const guff::v1::PoseFormat formats[3] = {guff::v1::POSE_MODEL_F32, guff::v1::POSE_VERTICES_F32,
                                           guff::v1::POSE_VERTICES_Q16};
  std::unique_ptr<grpc::ClientContext> ctx[3];
  std::unique_ptr<grpc::ClientReaderWriter<guff::v1::ClientReport, guff::v1::Frame>> streams[3];
  Received got[3];
  for (int s = 0; s < 3; ++s) {
    ctx[s] = context(60);
    streams[s] = stub->Stream(ctx[s].get());
    ASSERT_TRUE(streams[s]->Write(report(30, formats[s])));
  }
  // Round robin, so that no stream falls far behind the others.
  for (int k = 0; k < 45; ++k)
    for (int s = 0; s < 3; ++s) {
      guff::v1::Frame f;
      ASSERT_TRUE(streams[s]->Read(&f)) << "stream " << s << " frame " << k;
      got[s].by_tick[f.tick()] = std::move(f);
    }
  for (int s = 0; s < 3; ++s) {
    ctx[s]->TryCancel();
    streams[s]->Finish();
  }

  const size_t nj = size_t(assets->num_joints), nv = size_t(assets->num_vertices);
  std::vector<Transform> model(nj);
  std::vector<Vec3> lbs(nv), f32(nv), q16(nv);
  const double conversion = assets->max_conversion_error;
  double worst_f32 = 0.0, worst_q16_excess = 0.0;
  int compared = 0, blended = 0, ticks = 0;
  for (const auto& [tick, mf] : got[0].by_tick) {
    const auto vf = got[1].by_tick.find(tick);
    const auto qf = got[2].by_tick.find(tick);
    if (vf == got[1].by_tick.end() || qf == got[2].by_tick.end()) continue;
    ++ticks;
    for (const auto& ch : mf.characters()) {
      const auto same = [&](const guff::v1::Frame& frame) -> const guff::v1::CharacterFrame* {
        for (const auto& c : frame.characters())
          if (c.id() == ch.id()) return &c;
        return nullptr;
      };
      const guff::v1::CharacterFrame* vc = same(vf->second);
      const guff::v1::CharacterFrame* qc = same(qf->second);
      ASSERT_TRUE(vc && qc) << "tick " << tick << " id " << ch.id();
      ASSERT_EQ(vc->clock(), ch.clock());  // the same sampled clock: the same pose
      ASSERT_TRUE(net::decode_joints_f32(ch.pose(), model));
      ASSERT_TRUE(net::decode_vertices_f32(vc->pose(), f32));
      ASSERT_TRUE(net::decode_vertices_q16(qc->pose(), q16));
      ASSERT_TRUE(client::skin_vertices(*assets, model, lbs));
      if (ch.following_index() >= 0) ++blended;
      ++compared;
      Aabb box;
      double max_coordinate = 0.0;
      for (const Vec3& p : f32) {
        box.add(p);
        for (int c = 0; c < 3; ++c) max_coordinate = std::max(max_coordinate, std::fabs(double(p[c])));
      }
      // Float rounding of the two skinning computations: 2^-20 of the largest coordinate (16 ulp).
      const double rounding = std::ldexp(max_coordinate, -20);
      for (size_t v = 0; v < nv; ++v) {
        const double d = glm::length(glm::dvec3(lbs[v]) - glm::dvec3(f32[v]));
        worst_f32 = std::max(worst_f32, d);
        ASSERT_LE(d, conversion + rounding) << "tick " << tick << " id " << ch.id() << " vertex " << v;
        for (int c = 0; c < 3; ++c) {
          const double e = std::fabs(double(lbs[v][c]) - double(q16[v][c]));
          const double bound = conversion + rounding + net::vertex_q16_error_bound(box.min[c], box.max[c]);
          worst_q16_excess = std::max(worst_q16_excess, e / bound);
          ASSERT_LE(e, bound) << "q16: tick " << tick << " id " << ch.id() << " vertex " << v << " axis " << c;
        }
      }
    }
  }
  EXPECT_GE(ticks, 10) << "the three streams shared too few ticks";
  EXPECT_EQ(compared, ticks * static_cast<int>(ids.size()));
  std::printf(
      "[ %d ticks x %zu soldiers (%d blending): |LBS - POSE_VERTICES_F32| max %.3g (max_conversion_error "
      "%.3g); POSE_VERTICES_Q16 at most %.3f of conversion + rounding + q16 bound ]\n",
      ticks, ids.size(), blended, worst_f32, conversion, worst_q16_excess);
}

}  // namespace
}  // namespace guff::test
