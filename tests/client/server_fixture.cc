#include "tests/client/server_fixture.h"

#include <cstdlib>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "server/testing/fake_embedder.h"
#include "tests/client/tiny_foray.h"

namespace radarplace::client::testing {

namespace {
std::string MakeTempDir(const std::string& stem) {
  std::string pattern = ::testing::TempDir() + "/" + stem + "-XXXXXX";
  char* made = ::mkdtemp(pattern.data());
  EXPECT_NE(made, nullptr);
  return pattern;
}
}  // namespace

const TinyWorld& World() {
  static const TinyWorld* world = [] {
    auto* w = new TinyWorld;
    w->root = MakeTempDir("client-world");
    w->teach = w->root + "/teach";
    w->query = w->root + "/query";
    w->tokens = w->root + "/tokens.txt";
    EXPECT_TRUE(WriteTinyForay(w->teach, StraightDrive(0, 2, 40, 0, 0)).ok());
    EXPECT_TRUE(WriteTinyForay(w->query, StraightDrive(1, 2, 30, 0.5, 0.05),
                               1'600'000'100'000'000).ok());
    std::ofstream(w->tokens) << "# test tokens\n"
                             << kOperatorToken << " operator ops\n"
                             << kVehicleToken << " vehicle car-1\n";
    return w;
  }();
  return *world;
}

std::unique_ptr<server::Server> StartTestServer(const ServerSpec& spec) {
  server::ServerOptions options;
  options.listen_address = absl::StrCat("127.0.0.1:", spec.port);
  options.embedding_service = spec.embedding;
  options.map_service = spec.map;
  if (spec.embedding || spec.embedding_target.empty()) {
    server::testing::FakeEmbedderOptions fake;
    fake.width = 32;
    fake.metres_per_pixel = 1.0;
    fake.dim = 32;
    options.embedder = std::make_shared<server::testing::FakeEmbedder>(fake);
  }
  options.embedding_target = spec.embedding_target;
  if (spec.tokens) {
    options.tokens_file = World().tokens;
    options.embedding_target_token = kOperatorToken;
  }
  if (spec.map) options.data_dir = MakeTempDir("routes");
  options.scan_context_rerank.candidates = spec.scan_context_rerank;
  options.threads = 16;  // a sync server refuses calls (RESOURCE_EXHAUSTED) beyond its threads
  auto server = server::StartServer(options);
  EXPECT_TRUE(server.ok()) << server.status();
  return server.ok() ? std::move(*server) : nullptr;
}

std::unique_ptr<RadarplaceClient> ClientFor(const std::vector<std::string>& targets,
                                            const std::string& token, int attempts) {
  ClientOptions options;
  options.map_targets = targets;
  options.connection.token = token;
  options.connection.deadline_s = 10;
  options.connection.retry.max_attempts = attempts;
  options.connection.retry.initial_backoff_s = 0.05;
  options.connection.retry.max_backoff_s = 0.5;
  auto client = RadarplaceClient::Create(options);
  EXPECT_TRUE(client.ok()) << client.status();
  return client.ok() ? std::move(*client) : nullptr;
}

}  // namespace radarplace::client::testing
