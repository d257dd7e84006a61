// deploy/ cannot rot: the example config parses with the real guffd, the ConfigMap holds exactly
// that file, and the Dockerfile and manifests agree on its paths and port.
#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>

#include "guff/base/json_reader.h"
#include "guffd_config.h"
#include "net/net_support.h"

namespace guff::test {
namespace {

// The repository this test was compiled from (tests/net/deploy_test.cpp, three levels down).
std::string repo_root() { return GUFF_SOURCE_DIR; }

std::string deploy(const std::string& name) { return repo_root() + "/deploy/" + name; }

bool contains(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

TEST(GuffdConfigDeploy, ExampleConfigIsAcceptedByGuffd) {
  ASSERT_TRUE(std::filesystem::exists(deploy("guffd.json"))) << deploy("guffd.json");
  std::string out, err;
  ASSERT_EQ(run_command(bin_path("guffd") + " --config '" + deploy("guffd.json") + "' --print-config", &out, &err), 0)
      << err;
  auto printed = server::parse_guffd_config(out, "printed", "/unused");
  ASSERT_TRUE(printed.ok()) << printed.error().to_string() << "\n" << out;
  auto direct = server::load_guffd_config(deploy("guffd.json"));
  ASSERT_TRUE(direct.ok()) << direct.error().to_string();
  EXPECT_EQ(*printed, *direct);
  // What the manifests and the image rely on.
  EXPECT_EQ(direct->listen, "0.0.0.0:7777");
  EXPECT_EQ(direct->token_file, "/etc/guff/secret/tokens");
  EXPECT_EQ(direct->tls_cert, "/etc/guff/secret/tls.crt");
  EXPECT_EQ(direct->tls_key, "/etc/guff/secret/tls.key");
  EXPECT_FALSE(direct->demo);
}

// The example states every setting guffd has (a new one cannot be forgotten there): the keys of
// guffd's own --print-config are the example's, in the same order.
TEST(GuffdConfigDeploy, ExampleConfigNamesEverySetting) {
  std::string out, err;
  ASSERT_EQ(run_command(bin_path("guffd") + " --print-config", &out, &err), 0) << err;
  auto printed = read_json(out, "guffd --print-config");
  ASSERT_TRUE(printed.ok()) << printed.error().to_string() << "\n" << out;
  auto example = read_json(read_file(deploy("guffd.json")), "deploy/guffd.json");
  ASSERT_TRUE(example.ok()) << example.error().to_string();
  std::vector<std::string> want, got;
  for (const JsonMember& m : printed->members) want.push_back(m.key);
  for (const JsonMember& m : example->members) got.push_back(m.key);
  EXPECT_EQ(got, want) << out;
  EXPECT_GE(want.size(), 15u) << out;  // the printout is the full list, not an empty object
  for (const char* key : {"max_characters", "tick_budget_share"})
    EXPECT_NE(std::find(got.begin(), got.end(), key), got.end()) << key;
}

TEST(GuffdConfigDeploy, ConfigMapHoldsTheExampleConfig) {
  const std::string config = read_file(deploy("guffd.json"));
  std::istringstream yaml(read_file(deploy("k8s/configmap.yaml")));
  // The block scalar under "guffd.json: |", with its indentation removed.
  std::string line, block;
  size_t indent = std::string::npos;
  bool in_block = false;
  while (std::getline(yaml, line)) {
    if (!in_block) {
      in_block = line.find("guffd.json: |") != std::string::npos;
      continue;
    }
    if (line.find_first_not_of(' ') == std::string::npos) {
      block += "\n";
      continue;
    }
    const size_t lead = line.find_first_not_of(' ');
    if (indent == std::string::npos) indent = lead;
    if (lead < indent) break;
    block += line.substr(indent) + "\n";
  }
  ASSERT_TRUE(in_block) << "no 'guffd.json: |' in deploy/k8s/configmap.yaml";
  EXPECT_EQ(block, config) << "deploy/k8s/configmap.yaml must hold deploy/guffd.json verbatim";
}

TEST(GuffdConfigDeploy, ImageAndManifestsAgreeWithTheConfig) {
  const std::string dockerfile = read_file(deploy("Dockerfile"));
  const std::string deployment = read_file(deploy("k8s/deployment.yaml"));
  const std::string service = read_file(deploy("k8s/service.yaml"));
  const std::string secret = read_file(deploy("k8s/secret.yaml"));
  EXPECT_TRUE(contains(dockerfile, "COPY deploy/guffd.json /etc/guff/guffd.json"));
  EXPECT_TRUE(contains(dockerfile, "CMD [\"--config\", \"/etc/guff/guffd.json\"]"));
  EXPECT_TRUE(contains(dockerfile, "EXPOSE 7777"));
  EXPECT_TRUE(contains(dockerfile, "USER 10001"));
  EXPECT_TRUE(contains(dockerfile, "tools/install-deps.sh"));
  EXPECT_TRUE(contains(deployment, "args: [\"--config\", \"/etc/guff/guffd.json\"]"));
  EXPECT_TRUE(contains(deployment, "mountPath: /etc/guff/guffd.json"));
  EXPECT_TRUE(contains(deployment, "mountPath: /etc/guff/secret"));
  EXPECT_TRUE(contains(deployment, "containerPort: 7777"));
  EXPECT_TRUE(contains(deployment, "runAsUser: 10001"));
  EXPECT_TRUE(contains(deployment, "secretName: guffd-secret"));
  EXPECT_TRUE(contains(deployment, "name: guffd-config"));
  EXPECT_TRUE(contains(service, "port: 7777"));
  // Every file the config reads from the Secret's mount is a key of the Secret.
  for (const char* key : {"tokens", "tls.crt", "tls.key"})
    EXPECT_TRUE(contains(secret, std::string("  ") + key + ": |")) << key;
}

}  // namespace
}  // namespace guff::test
