// Who may do what, against the real guffd with two tokens (docs/network.md "Ownership"): a table
// of every RPC and every Command, each made by the owner of what it acts on, by another client,
// without a token and with a wrong token. And the rule for shots: only from an entity the caller
// added; what they hit is the game's (any character on the ray).
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "net/net_support.h"

namespace guff::test {
namespace {

using grpc::StatusCode;

constexpr const char* kAlice = "alice-0123456789abcdef";
constexpr const char* kBob = "bob-0123456789abcdef00";
constexpr const char* kWrong = "mallory-0123456789abcd";

// A guffd with alice's and bob's tokens, and calls made as any of them.
struct Server {
  std::string dir = temp_dir("ownership");
  std::unique_ptr<Guffd> guffd;
  std::unique_ptr<guff::v1::Guff::Stub> stub;

  Server() {
    std::ofstream(dir + "/tokens") << kAlice << "\n" << kBob << "\n";
    guffd = std::make_unique<Guffd>(std::vector<std::string>{"--token-file", dir + "/tokens", "--tick-rate", "60"});
    stub = guffd->stub();
  }

  uint32_t spawn(const std::string& token, float x = 0.0f, float y = 0.0f) {
    guff::v1::SpawnRequest req;
    req.set_type("soldier");
    req.mutable_position()->set_x(x);
    req.mutable_position()->set_y(y);
    guff::v1::SpawnReply reply;
    const grpc::Status s = stub->Spawn(context(5, token).get(), req, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply.id();
  }
  grpc::Status command(const guff::v1::CommandRequest& req, const std::string& token,
                       guff::v1::CommandReply* reply = nullptr) {
    guff::v1::CommandReply r;
    return stub->Command(context(5, token).get(), req, reply ? reply : &r);
  }
  uint32_t add_entity(const std::string& token, float x = 0.0f, float y = 0.0f) {
    guff::v1::CommandRequest req;
    req.mutable_add_entity()->mutable_position()->set_x(x);
    req.mutable_add_entity()->mutable_position()->set_y(y);
    guff::v1::CommandReply reply;
    const grpc::Status s = command(req, token, &reply);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return reply.entity();
  }
  // A shot from `shooter` along +X at height 40 through y (a soldier at (0, y) is on the ray).
  grpc::Status fire(uint32_t shooter, float y, const std::string& token) {
    guff::v1::CommandRequest req;
    auto* f = req.mutable_fire();
    f->set_shooter(shooter);
    f->mutable_origin()->set_x(-500.0f);
    f->mutable_origin()->set_y(y);
    f->mutable_origin()->set_z(40.0f);
    f->mutable_direction()->set_x(1.0f);
    return command(req, token);
  }
  guff::v1::Snapshot snapshot() {
    guff::v1::Snapshot snap;
    EXPECT_TRUE(stub->GetSnapshot(context(5, kAlice).get(), {}, &snap).ok());
    return snap;
  }
  int life(uint32_t id) {
    const guff::v1::Snapshot snap = snapshot();
    for (const auto& c : snap.characters())
      if (c.id() == id) return c.life();
    return -100;
  }
  // Waits until the world has ticked `n` more times (commands queue for the next tick).
  void ticks(uint64_t n) {
    const uint64_t from = snapshot().tick();
    ASSERT_TRUE(wait_until([&] { return snapshot().tick() >= from + n; }));
  }
};

guff::v1::CommandRequest event(uint32_t id) {
  guff::v1::CommandRequest r;
  r.mutable_event()->set_id(id);
  r.mutable_event()->set_event("detect");
  return r;
}
guff::v1::CommandRequest force_state(uint32_t id) {
  guff::v1::CommandRequest r;
  r.mutable_force_state()->set_id(id);
  r.mutable_force_state()->set_state("attack");
  return r;
}
guff::v1::CommandRequest damage(uint32_t id) {
  guff::v1::CommandRequest r;
  r.mutable_damage()->set_id(id);
  r.mutable_damage()->set_hits(1);
  return r;
}
guff::v1::CommandRequest move_entity(uint32_t entity) {
  guff::v1::CommandRequest r;
  r.mutable_move_entity()->set_entity(entity);
  r.mutable_move_entity()->mutable_position()->set_x(50.0f);
  return r;
}

// One row: the call, made as `token` on what alice (the owner) made for it just before, and the
// status each caller gets. A new RPC is one more row.
struct Row {
  const char* what;
  std::function<grpc::Status(Server&, const std::string& token)> call;
  StatusCode owner, other, anonymous, wrong;
};

const std::vector<Row>& rows() {
  constexpr StatusCode OK = StatusCode::OK, DENIED = StatusCode::PERMISSION_DENIED,
                       UNAUTH = StatusCode::UNAUTHENTICATED, NOT_FOUND = StatusCode::NOT_FOUND;
  static const std::vector<Row> table = {
      {"GetServerInfo",
       [](Server& s, const std::string& t) {
         guff::v1::ServerInfo r;
         return s.stub->GetServerInfo(context(5, t).get(), {}, &r);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"ListTypes",
       [](Server& s, const std::string& t) {
         guff::v1::ListTypesReply r;
         return s.stub->ListTypes(context(5, t).get(), {}, &r);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"GetTypeAssets",
       [](Server& s, const std::string& t) {
         guff::v1::GetTypeAssetsRequest req;
         req.set_type("soldier");
         guff::v1::TypeAssets r;
         return s.stub->GetTypeAssets(context(5, t).get(), req, &r);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"Spawn",
       [](Server& s, const std::string& t) {
         guff::v1::SpawnRequest req;
         req.set_type("soldier");
         guff::v1::SpawnReply r;
         return s.stub->Spawn(context(5, t).get(), req, &r);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"Despawn",
       [](Server& s, const std::string& t) {
         guff::v1::DespawnRequest req;
         req.set_id(s.spawn(kAlice));
         guff::v1::DespawnReply r;
         return s.stub->Despawn(context(5, t).get(), req, &r);
       },
       OK, DENIED, UNAUTH, UNAUTH},
      {"Command.event", [](Server& s, const std::string& t) { return s.command(event(s.spawn(kAlice)), t); }, OK,
       DENIED, UNAUTH, UNAUTH},
      {"Command.force_state",
       [](Server& s, const std::string& t) { return s.command(force_state(s.spawn(kAlice)), t); }, OK, DENIED, UNAUTH,
       UNAUTH},
      {"Command.damage", [](Server& s, const std::string& t) { return s.command(damage(s.spawn(kAlice)), t); }, OK,
       DENIED, UNAUTH, UNAUTH},
      {"Command.move_entity",
       [](Server& s, const std::string& t) { return s.command(move_entity(s.add_entity(kAlice)), t); }, OK, DENIED,
       UNAUTH, UNAUTH},
      {"Command.fire", [](Server& s, const std::string& t) { return s.fire(s.add_entity(kAlice), -3000.0f, t); }, OK,
       DENIED, UNAUTH, UNAUTH},
      {"Command.fire (unknown shooter)", [](Server& s, const std::string& t) { return s.fire(987654, -3000.0f, t); },
       NOT_FOUND, NOT_FOUND, UNAUTH, UNAUTH},
      {"Command.fire (shooter 0)", [](Server& s, const std::string& t) { return s.fire(0, -3000.0f, t); }, NOT_FOUND,
       NOT_FOUND, UNAUTH, UNAUTH},
      {"Command.add_entity",
       [](Server& s, const std::string& t) {
         guff::v1::CommandRequest req;
         req.mutable_add_entity()->set_player(true);
         return s.command(req, t);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"GetSnapshot",
       [](Server& s, const std::string& t) {
         guff::v1::GetSnapshotRequest req;
         req.set_include_binary(true);
         guff::v1::Snapshot r;
         return s.stub->GetSnapshot(context(5, t).get(), req, &r);
       },
       OK, OK, UNAUTH, UNAUTH},
      {"Stream (watching alice's character)",
       [](Server& s, const std::string& t) {
         s.spawn(kAlice);
         auto ctx = context(10, t);
         auto stream = s.stub->Stream(ctx.get());
         stream->Write(report(30));
         guff::v1::Frame f;
         if (stream->Read(&f) && f.characters_size() > 0) {
           ctx->TryCancel();
           (void)stream->Finish();
           return grpc::Status::OK;
         }
         return stream->Finish();
       },
       OK, OK, UNAUTH, UNAUTH},
  };
  return table;
}

TEST(Ownership, EveryRpcAndCommandByOwnerOtherClientNoTokenAndWrongToken) {
  Server s;
  ASSERT_GT(s.guffd->port(), 0);
  int checked = 0;
  for (const Row& row : rows()) {
    struct Caller {
      const char* name;
      std::string token;
      StatusCode expected;
    };
    for (const Caller& c : {Caller{"owner", kAlice, row.owner}, Caller{"other client", kBob, row.other},
                            Caller{"no token", "", row.anonymous}, Caller{"wrong token", kWrong, row.wrong}}) {
      const grpc::Status got = row.call(s, c.token);
      EXPECT_EQ(got.error_code(), c.expected) << row.what << " by " << c.name << ": \"" << got.error_message() << "\"";
      if (!got.ok()) {
        EXPECT_FALSE(got.error_message().empty()) << row.what << " by " << c.name;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4 * static_cast<int>(rows().size()));
  EXPECT_EQ(s.guffd->stop(), 0);
}

// Issue 13 (2): six Fire commands with a shooter that does not exist killed another client's
// character. Now each is NOT_FOUND and queues nothing.
TEST(Ownership, ShotsFromUnknownOrOthersEntitiesAreRefusedAndHitNobody) {
  Server s;
  ASSERT_GT(s.guffd->port(), 0);
  const uint32_t bobs = s.spawn(kBob, 0.0f, 2000.0f);
  const uint32_t bobs_gun = s.add_entity(kBob, -500.0f, 2000.0f);
  s.ticks(1);
  const int life = s.life(bobs);
  ASSERT_GT(life, 0);
  for (int i = 0; i < 6; ++i) {
    const grpc::Status unknown = s.fire(4242 + static_cast<uint32_t>(i), 2000.0f, kAlice);
    EXPECT_EQ(unknown.error_code(), StatusCode::NOT_FOUND) << unknown.error_message();
    EXPECT_EQ(unknown.error_message(), "no entity " + std::to_string(4242 + i));
    EXPECT_EQ(s.fire(0, 2000.0f, kAlice).error_code(), StatusCode::NOT_FOUND);
    const grpc::Status borrowed = s.fire(bobs_gun, 2000.0f, kAlice);
    EXPECT_EQ(borrowed.error_code(), StatusCode::PERMISSION_DENIED);
    EXPECT_EQ(borrowed.error_message(), "entity " + std::to_string(bobs_gun) + " was added by another client");
  }
  // A command that had been queued would have been applied on the next tick.
  s.ticks(3);
  EXPECT_EQ(s.life(bobs), life);
  EXPECT_EQ(s.guffd->stop(), 0);
}

// The other side of the rule: a shot from the caller's own entity hits whichever character is on
// its ray, another client's included (that is the game), and costs it one hit's life.
TEST(Ownership, ShotsFromOwnEntitiesHitAnyonesCharacter) {
  Server s;
  ASSERT_GT(s.guffd->port(), 0);
  const uint32_t bobs = s.spawn(kBob, 0.0f, 2000.0f);
  const uint32_t alices_gun = s.add_entity(kAlice, -500.0f, 2000.0f);
  s.ticks(1);
  const int life = s.life(bobs);
  ASSERT_GT(life, 0);
  ASSERT_TRUE(s.fire(alices_gun, 2000.0f, kAlice).ok());
  s.ticks(2);
  EXPECT_EQ(s.life(bobs), life - 1);
  // Damage, by contrast, is control of a character: the owner's alone.
  EXPECT_EQ(s.command(damage(bobs), kAlice).error_code(), StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(s.guffd->stop(), 0);
}

// Without tokens there is no ownership, but a shooter must still exist.
TEST(Ownership, OpenServerStillNeedsAnExistingShooter) {
  Guffd server({});
  ASSERT_GT(server.port(), 0);
  auto stub = server.stub();
  guff::v1::CommandRequest req;
  req.mutable_fire()->set_shooter(77);
  req.mutable_fire()->mutable_direction()->set_x(1.0f);
  guff::v1::CommandReply reply;
  EXPECT_EQ(stub->Command(context().get(), req, &reply).error_code(), StatusCode::NOT_FOUND);
  guff::v1::CommandRequest add;
  add.mutable_add_entity();
  ASSERT_TRUE(stub->Command(context().get(), add, &reply).ok());
  req.mutable_fire()->set_shooter(reply.entity());
  EXPECT_TRUE(stub->Command(context().get(), req, &reply).ok());
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
