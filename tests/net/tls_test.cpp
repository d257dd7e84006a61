// TLS end to end: a CA and a server certificate made with the openssl CLI at test time, the real
// guffd serving with --tls-cert/--tls-key, real gRPC stubs and the real guff client.
#include <fstream>
#include <string>

#include "net/net_support.h"
#include "net/web_support.h"

namespace guff::test {
namespace {

constexpr const char* kToken = "tls-token-1";

std::string quote(const std::string& s) { return "'" + s + "'"; }

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

class Tls : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string out;
    has_openssl_ = run_command("command -v openssl", &out) == 0;
    if (!has_openssl_) return;
    dir_ = new std::string(temp_dir("tls"));
    const std::string d = quote(*dir_) + "/";
    const std::string ec = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    // The CA the server's certificate chains to, a server certificate for 127.0.0.1 and
    // localhost (subjectAltName), and an unrelated CA a client may wrongly trust.
    const std::string steps[] = {
        "openssl req -batch -x509" + ec + " -days 2 -subj '/CN=Guff test CA' -keyout " + d + "ca.key -out " + d +
            "ca.pem -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign",
        "openssl req -batch" + ec + " -subj '/CN=localhost' -keyout " + d + "server.key -out " + d +
            "server.csr -addext subjectAltName=IP:127.0.0.1,DNS:localhost",
        "openssl x509 -req -days 2 -in " + d + "server.csr -CA " + d + "ca.pem -CAkey " + d +
            "ca.key -CAcreateserial -out " + d + "server.pem -copy_extensions copyall",
        "openssl req -batch -x509" + ec + " -days 2 -subj '/CN=Some other CA' -keyout " + d + "other.key -out " + d +
            "other.pem -addext basicConstraints=critical,CA:TRUE",
        "openssl verify -CAfile " + d + "ca.pem " + d + "server.pem",
    };
    log_ = new std::string;
    certs_ok_ = true;
    for (const std::string& step : steps) {
      std::string err;
      const int rc = run_command(step, &out, &err);
      *log_ += "$ " + step + "\n" + out + err;
      if (rc != 0) {
        certs_ok_ = false;
        break;
      }
    }
    std::ofstream(*dir_ + "/tokens.txt") << kToken << "\n";
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete log_;
    dir_ = log_ = nullptr;
  }
  void SetUp() override {
    if (!has_openssl_)
      GTEST_SKIP() << "the openssl CLI is not on PATH (tools/install-deps.sh installs it): TLS tests skipped";
    ASSERT_TRUE(certs_ok_) << "generating the test certificates failed:\n" << *log_;
  }

  static std::string path(const std::string& name) { return *dir_ + "/" + name; }
  static std::string pem(const std::string& name) { return read_file(path(name)); }

  // guffd serving TLS with the test certificate (and tokens).
  static std::vector<std::string> tls_args() {
    return {"--tls-cert", path("server.pem"), "--tls-key", path("server.key"), "--token-file", path("tokens.txt")};
  }

  static std::unique_ptr<guff::v1::Guff::Stub> stub(const std::string& address,
                                                    std::shared_ptr<grpc::ChannelCredentials> creds,
                                                    const std::string& target_name = "") {
    grpc::ChannelArguments ch;
    ch.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // no connection shared between cases
    if (!target_name.empty()) ch.SetSslTargetNameOverride(target_name);
    return guff::v1::Guff::NewStub(grpc::CreateCustomChannel(address, std::move(creds), ch));
  }
  static std::shared_ptr<grpc::ChannelCredentials> trusting(const std::string& ca_file) {
    grpc::SslCredentialsOptions o;
    o.pem_root_certs = pem(ca_file);
    return grpc::SslCredentials(o);
  }

  static grpc::Status info(guff::v1::Guff::Stub& s, const std::string& token, guff::v1::ServerInfo* out = nullptr) {
    guff::v1::ServerInfo reply;
    const grpc::Status status = s.GetServerInfo(context(5, token).get(), {}, &reply);
    if (out) *out = reply;
    return status;
  }

  static inline bool has_openssl_ = false;
  static inline bool certs_ok_ = false;
  static inline std::string* dir_ = nullptr;
  static inline std::string* log_ = nullptr;
};

TEST_F(Tls, StubTrustingTheCaSpawnsAndStreams) {
  Guffd server(tls_args());
  ASSERT_GT(server.port(), 0);
  auto s = stub(server.address(), trusting("ca.pem"));
  guff::v1::ServerInfo si;
  const grpc::Status st = info(*s, kToken, &si);
  ASSERT_TRUE(st.ok()) << st.error_code() << ": " << st.error_message();
  EXPECT_TRUE(si.auth_required());
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  req.mutable_position()->set_x(25.0f);
  guff::v1::SpawnReply spawned;
  ASSERT_TRUE(s->Spawn(context(5, kToken).get(), req, &spawned).ok());
  ASSERT_NE(spawned.id(), 0u);

  auto ctx = context(10, kToken);
  auto stream = s->Stream(ctx.get());
  ASSERT_TRUE(stream->Write(report(30, guff::v1::POSE_JOINTS_QUANTIZED)));
  int with_pose = 0;
  uint64_t last_tick = 0;
  for (int i = 0; i < 10; ++i) {
    guff::v1::Frame f;
    ASSERT_TRUE(stream->Read(&f)) << "frame " << i;
    EXPECT_GT(f.tick(), last_tick);
    last_tick = f.tick();
    for (const auto& c : f.characters())
      if (c.id() == spawned.id() && !c.pose().empty() && c.position().x() == 25.0f) ++with_pose;
  }
  EXPECT_EQ(with_pose, 10);
  stream->WritesDone();
  guff::v1::Frame rest;
  while (stream->Read(&rest)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(server.stop(), 0);
}

// The viewer serves https and wss with the same certificate, and still wants the token.
TEST_F(Tls, ViewerServesWssWithTheServersCertificate) {
  std::vector<std::string> args = tls_args();
  args.insert(args.end(), {"--http", "127.0.0.1:0"});
  Guffd server(args);
  ASSERT_GT(server.http_port(), 0);
  EXPECT_EQ(server.viewer_url().rfind("https://", 0), 0u) << server.viewer_url();
  EXPECT_EQ(http_request(server.http_port(), "/").status, 0);  // plain HTTP gets nothing
  boost::asio::ssl::context trust(boost::asio::ssl::context::tls_client);
  trust.load_verify_file(path("ca.pem"));
  trust.set_verify_mode(boost::asio::ssl::verify_peer);
  {
    TlsWebClient web(trust);
    ASSERT_EQ(web.connect(server.http_port(), "https://127.0.0.1:" + std::to_string(server.http_port())), "");
    ASSERT_TRUE(web.send(web::hello(kToken)));
    const WebMessage listed = web.call(1, "ListTypes", guff::v1::ListTypesRequest());
    EXPECT_EQ(listed.code, 0u) << listed.message;
    ASSERT_TRUE(web.send(report_bytes(30, guff::v1::POSE_JOINTS_QUANTIZED)));
    guff::v1::Frame f;
    ASSERT_TRUE(web.read_frame(f));
    EXPECT_GT(f.tick(), 0u);
  }
  {
    TlsWebClient web(trust);
    ASSERT_EQ(web.connect(server.http_port()), "");
    ASSERT_TRUE(web.send(web::hello("not-the-token")));
    EXPECT_EQ(web.call(1, "ListTypes", guff::v1::ListTypesRequest()).code,
              static_cast<uint32_t>(grpc::StatusCode::UNAUTHENTICATED));
  }
  {  // a client trusting another CA does not get through
    boost::asio::ssl::context other(boost::asio::ssl::context::tls_client);
    other.load_verify_file(path("other.pem"));
    other.set_verify_mode(boost::asio::ssl::verify_peer);
    TlsWebClient web(other);
    EXPECT_NE(web.connect(server.http_port()), "");
  }
  EXPECT_EQ(server.stop(), 0);
}

TEST_F(Tls, CertificateNameIsChecked) {
  Guffd server(tls_args());
  ASSERT_GT(server.port(), 0);
  // The certificate names 127.0.0.1 and localhost; an override to either passes, another fails.
  EXPECT_TRUE(info(*stub(server.address(), trusting("ca.pem"), "localhost"), kToken).ok());
  const grpc::Status wrong = info(*stub(server.address(), trusting("ca.pem"), "guff.example.com"), kToken);
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAVAILABLE) << wrong.error_message();
  EXPECT_EQ(server.stop(), 0);
}

TEST_F(Tls, InsecureClientAndWrongCaAreRefused) {
  Guffd server(tls_args());
  ASSERT_GT(server.port(), 0);
  const grpc::Status plain = info(*stub(server.address(), grpc::InsecureChannelCredentials()), kToken);
  EXPECT_EQ(plain.error_code(), grpc::StatusCode::UNAVAILABLE) << plain.error_message();
  const grpc::Status other = info(*stub(server.address(), trusting("other.pem")), kToken);
  EXPECT_EQ(other.error_code(), grpc::StatusCode::UNAVAILABLE) << other.error_message();
  // The server is unharmed by the failed handshakes.
  EXPECT_TRUE(info(*stub(server.address(), trusting("ca.pem")), kToken).ok());
  EXPECT_EQ(server.stop(), 0);
}

TEST_F(Tls, TokensStillRequiredOverTls) {
  Guffd server(tls_args());
  ASSERT_GT(server.port(), 0);
  auto s = stub(server.address(), trusting("ca.pem"));
  EXPECT_EQ(info(*s, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(info(*s, "not-the-token").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  guff::v1::SpawnRequest req;
  req.set_type("soldier");
  guff::v1::SpawnReply spawned;
  EXPECT_EQ(s->Spawn(context(5).get(), req, &spawned).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  auto ctx = context(5);
  auto stream = s->Stream(ctx.get());
  stream->Write(report(30));
  guff::v1::Frame f;
  EXPECT_FALSE(stream->Read(&f));
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(info(*s, kToken).ok());
  EXPECT_EQ(server.stop(), 0);
}

TEST_F(Tls, GuffClientWithTlsCa) {
  // TLS configured through a config file with relative paths (resolved against its directory).
  write(
      path("guffd-tls.json"),
      R"({"tls_cert": "server.pem", "tls_key": "server.key", "token_file": "tokens.txt", "demo": true, "demo_soldiers": 2})");
  Guffd server({"--config", path("guffd-tls.json")});
  ASSERT_GT(server.port(), 0);
  const std::string guff = bin_path("guff") + " ";
  const std::string at = " --server " + server.address() + " --token " + kToken;
  const std::string ca = " --tls-ca " + quote(path("ca.pem"));
  std::string out, err;
  ASSERT_EQ(run_command(guff + "spawn --json --x 7" + at + ca, &out, &err), 0) << err;
  EXPECT_EQ(out, "{\"id\": 3}\n");  // after the two demo soldiers
  ASSERT_EQ(run_command(guff + "snapshot --json" + at + ca, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"id\": 3"), std::string::npos) << out;
  ASSERT_EQ(run_command(guff + "watch --json --fps 20 --seconds 1 --ids 3" + at + ca, &out, &err), 0) << err;
  EXPECT_NE(out.find("\"id\": 3"), std::string::npos) << out;
  // --tls-server-name: a name the certificate holds passes, another does not.
  EXPECT_EQ(run_command(guff + "snapshot" + at + ca + " --tls-server-name localhost", &out, &err), 0) << err;
  EXPECT_NE(run_command(guff + "snapshot" + at + ca + " --tls-server-name guff.example.com", &out, &err), 0);
  EXPECT_NE(err.find("unavailable"), std::string::npos) << err;
  // Without TLS, trusting another CA, or without the token: refused.
  EXPECT_NE(run_command(guff + "snapshot" + at, &out, &err), 0);
  EXPECT_NE(err.find("unavailable"), std::string::npos) << err;
  EXPECT_NE(run_command(guff + "snapshot" + at + " --tls-ca " + quote(path("other.pem")), &out, &err), 0);
  EXPECT_NE(err.find("unavailable"), std::string::npos) << err;
  EXPECT_NE(run_command(guff + "snapshot --server " + server.address() + ca, &out, &err), 0);
  EXPECT_NE(err.find("(16)"), std::string::npos) << err;  // UNAUTHENTICATED
  // A CA file that is missing or holds no certificate is an error before connecting.
  EXPECT_EQ(run_command(guff + "snapshot" + at + " --tls-ca " + quote(path("absent.pem")), &out, &err), 1);
  EXPECT_NE(err.find("absent.pem': cannot read the file"), std::string::npos) << err;
  EXPECT_EQ(run_command(guff + "snapshot" + at + " --tls-ca " + quote(path("tokens.txt")), &out, &err), 1);
  EXPECT_NE(err.find("holds no PEM certificate"), std::string::npos) << err;
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace guff::test
