// In-process radarplace servers for the client tests: a model-free FakeEmbedder
// (server/testing) behind the real EmbeddingService and MapService, tokens with both
// roles, and tiny forays on disk shared by the suite.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "client/radarplace_client.h"
#include "server/server.h"

namespace radarplace::client::testing {

inline constexpr char kOperatorToken[] = "operator-token-1";
inline constexpr char kVehicleToken[] = "vehicle-token-1";

struct TinyWorld {
  std::string root;
  std::string teach;     // 40 poses along the street, heading east
  std::string query;     // 30 poses 1 m ahead and 0.5 m aside of teach poses
  std::string tokens;    // tokens file with both roles
};

// Writes the forays once per process under a temp directory.
const TinyWorld& World();

struct ServerSpec {
  bool embedding = true;
  bool map = true;
  std::string embedding_target;  // map-only servers
  int port = 0;
  bool tokens = true;
  // Places the map service re-ranks with Scan Context (ServerOptions::scan_context_rerank;
  // 0 = off).
  int scan_context_rerank = server::ServerOptions().scan_context_rerank.candidates;
};

// Starts a server; asserts on failure. Its routes live in a fresh directory.
std::unique_ptr<server::Server> StartTestServer(const ServerSpec& spec = {});

std::unique_ptr<RadarplaceClient> ClientFor(const std::vector<std::string>& targets,
                                            const std::string& token, int attempts = 3);

}  // namespace radarplace::client::testing
