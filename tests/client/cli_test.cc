// radarplace-client, the binary, against an in-process server on tiny forays.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include "nlohmann/json.hpp"
#include "tests/client/fake_map_service.h"
#include "tests/client/server_fixture.h"

namespace radarplace::client {
namespace {

using namespace testing;  // NOLINT: the fixture helpers

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr
};

CliRun Client(const std::string& args) {
  const std::string command =
      std::string(RADARPLACE_BINARY_DIR) + "/client/radarplace-client " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  CliRun run{-1, ""};
  if (!pipe) return run;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(ClientCliTest, EveryCommandHasHelp) {
  for (const char* command : {"--help", "teach --help", "localize --help", "routes --help",
                              "routes list --help", "routes show --help", "routes delete --help",
                              "loadtest --help"}) {
    CliRun run = Client(command);
    EXPECT_EQ(run.exit_code, 0) << command << "\n" << run.output;
    EXPECT_TRUE(Contains(run.output, "usage: radarplace-client")) << command;
  }
  CliRun unknown = Client("fly");
  EXPECT_EQ(unknown.exit_code, 2);
  CliRun missing = Client("teach --route r");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_TRUE(Contains(missing.output, "--foray")) << missing.output;
}

TEST(ClientCliTest, TeachLocalizeManageAndLoadTest) {
  // The recall bar below is the fake embedder's own on this street (Scan Context
  // re-ranking over the fake model's 22 m reach gives 0.77 here; see client_server_test).
  ServerSpec spec;
  spec.scan_context_rerank = 0;
  auto server = StartTestServer(spec);
  const std::string target = " --target " + server->target();
  const std::string op = target + " --token " + kOperatorToken;
  // Per-process names: CTest may run several of these binaries at once.
  const std::string stem = ::testing::TempDir() + "/cli-" + std::to_string(::getpid());
  const std::string out = stem + "-matches.csv";
  const std::string summary = stem + "-summary.json";

  CliRun teach = Client("teach --route street --foray " + World().teach + op);
  ASSERT_EQ(teach.exit_code, 0) << teach.output;
  EXPECT_TRUE(Contains(teach.output, "added 40 places")) << teach.output;
  EXPECT_TRUE(Contains(teach.output, "MB/s")) << teach.output;

  // Global flags before the command, a vehicle token from a file.
  const std::string token_file = stem + "-vehicle.token";
  std::ofstream(token_file) << kVehicleToken << "\n";
  CliRun localize = Client("--target " + server->target() + " --token-file " + token_file +
                        " localize --route street --foray " + World().query + " --stream --window 4"
                        " --map-foray " + World().teach + " --prepare cartesian --out " + out +
                        " --summary-json " + summary);
  ASSERT_EQ(localize.exit_code, 0) << localize.output;
  EXPECT_TRUE(Contains(localize.output, "Recall@1 (25 m): all")) << localize.output;
  EXPECT_TRUE(Contains(localize.output, "latency: p50")) << localize.output;
  EXPECT_TRUE(Contains(localize.output, "best candidate's query view: as driven")) << localize.output;
  std::ifstream csv(out);
  std::string line, header;
  std::getline(csv, header);
  EXPECT_TRUE(Contains(header, ",query_quarter_turns,query_lateral_offset_m,scan_context_distance")) << header;
  const auto fields = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(fields(line), fields(header)) << line;  // every row fills every column
  }
  EXPECT_EQ(rows, 30);
  std::ifstream summary_in(summary);
  nlohmann::json j = nlohmann::json::parse(summary_in);
  EXPECT_EQ(j["localized"], 30);
  EXPECT_GE(j["recall_at_1"]["all"].get<double>(), 0.8);
  // A 32x32 8-bit image (1 kB) and the scan's 4.8 kB Scan Context descriptor.
  EXPECT_LT(j["bytes_per_scan"]["sent"].get<int>(), 7000);
  EXPECT_TRUE(j["exact_denominators"].get<bool>());
  // The test server's model searches queries as driven only.
  const auto& view = j["best_view_share"];
  EXPECT_EQ(view["as_driven"].get<double>(), 1.0);
  EXPECT_EQ(view["turned"].get<double>(), 0.0);
  EXPECT_EQ(view["lateral"].get<double>(), 0.0);

  CliRun unary = Client("localize --route street --foray " + World().query + " --limit 5 --out " +
                     out + target + " --token " + kVehicleToken);
  ASSERT_EQ(unary.exit_code, 0) << unary.output;
  EXPECT_TRUE(Contains(unary.output, "5 of 5 scans")) << unary.output;

  CliRun list = Client("routes list" + op);
  ASSERT_EQ(list.exit_code, 0) << list.output;
  EXPECT_TRUE(Contains(list.output, "street")) << list.output;
  CliRun show = Client("routes show street --json" + op);
  ASSERT_EQ(show.exit_code, 0) << show.output;
  EXPECT_TRUE(Contains(show.output, "\"num_places\": \"40\"")) << show.output;

  CliRun load = Client("loadtest --route street --foray " + World().query +
                    " --concurrency 3 --duration 1 --scans 8 --json" + op);
  ASSERT_EQ(load.exit_code, 0) << load.output;
  const std::string json_text = load.output.substr(load.output.find('{'));
  nlohmann::json report = nlohmann::json::parse(json_text);
  EXPECT_GE(report["ok"].get<int>(), 1) << load.output;  // a loaded CI machine may be slow
  EXPECT_EQ(report["failed"].get<int>(), 0) << load.output;
  EXPECT_GT(report["latency_ms"]["p99"].get<double>(), 0) << load.output;
  // Stopped by itself: the duration plus calls in flight (each bounded by --deadline).
  EXPECT_LE(report["wall_s"].get<double>(), 12.0) << load.output;

  CliRun paced = Client("loadtest --route street --foray " + World().query +
                     " --concurrency 2 --duration 1 --rate 20 --scans 4" + op);
  ASSERT_EQ(paced.exit_code, 0) << paced.output;
  EXPECT_TRUE(Contains(paced.output, "20.0 QPS offered")) << paced.output;

  // A fleet of streams sending families; the server runs in this process, so its
  // usage is this process's.
  CliRun fleet = Client("loadtest --route street --foray " + World().query +
                        " --streams 12 --stream-hz 4 --duration 2 --scans 10 --send families"
                        " --server-pid " + std::to_string(::getpid()) + " --json" + op);
  ASSERT_EQ(fleet.exit_code, 0) << fleet.output;
  nlohmann::json streams = nlohmann::json::parse(fleet.output.substr(fleet.output.find('{')));
  EXPECT_GE(streams["streams"]["opened"].get<int>(), 12) << fleet.output;
  EXPECT_EQ(streams["failed"].get<int>(), 0) << fleet.output;
  EXPECT_GE(streams["ok"].get<int>(), 12) << fleet.output;  // at least one scan per vehicle
  EXPECT_GT(streams["server"]["rss_peak"].get<double>(), 0) << fleet.output;
  EXPECT_GE(streams["server"]["cpu_cores"].get<double>(), 0) << fleet.output;
  CliRun bad_streams = Client("loadtest --route street --foray " + World().query +
                              " --streams 3 --send photons" + op);
  EXPECT_EQ(bad_streams.exit_code, 2) << bad_streams.output;
  EXPECT_TRUE(Contains(bad_streams.output, "--send")) << bad_streams.output;

  CliRun vehicle_delete = Client("routes delete street" + target + " --token " + kVehicleToken);
  EXPECT_EQ(vehicle_delete.exit_code, 1);
  EXPECT_TRUE(Contains(vehicle_delete.output, "PERMISSION_DENIED")) << vehicle_delete.output;
  CliRun deleted = Client("routes delete street" + op);
  ASSERT_EQ(deleted.exit_code, 0) << deleted.output;
  CliRun gone = Client("routes show street" + op);
  EXPECT_EQ(gone.exit_code, 1);
}

TEST(ClientCliTest, ClearErrorsForCommonMistakes) {
  auto server = StartTestServer();
  CliRun unknown_route = Client("localize --route nowhere --foray " + World().query + " --target " +
                             server->target() + " --token " + kVehicleToken);
  EXPECT_EQ(unknown_route.exit_code, 1);
  EXPECT_TRUE(Contains(unknown_route.output, "NOT_FOUND")) << unknown_route.output;
  EXPECT_TRUE(Contains(unknown_route.output, "routes list")) << unknown_route.output;

  CliRun wrong_token = Client("routes list --target " + server->target() + " --token nope");
  EXPECT_EQ(wrong_token.exit_code, 1);
  EXPECT_TRUE(Contains(wrong_token.output, "UNAUTHENTICATED")) << wrong_token.output;
  EXPECT_TRUE(Contains(wrong_token.output, "--token")) << wrong_token.output;

  const std::string dead = "127.0.0.1:" + std::to_string(PickFreePort());
  CliRun unreachable = Client("routes show street --retries 2 --target " + dead);
  EXPECT_EQ(unreachable.exit_code, 1);
  EXPECT_TRUE(Contains(unreachable.output, "unreachable")) << unreachable.output;
  EXPECT_TRUE(Contains(unreachable.output, dead)) << unreachable.output;

  CliRun no_foray = Client("teach --route r --foray /nonexistent/foray --prepare polar --target " +
                        server->target() + " --token " + kOperatorToken);
  EXPECT_EQ(no_foray.exit_code, 1);
  EXPECT_TRUE(Contains(no_foray.output, "/nonexistent/foray")) << no_foray.output;

  // Polar scans are described by the embedding service; leaving the descriptor off
  // applies to the client's own images only.
  CliRun polar_bare = Client("teach --route r --foray " + World().teach +
                             " --prepare crop --no-scan-context --target " + server->target() +
                             " --token " + kOperatorToken);
  EXPECT_NE(polar_bare.exit_code, 0);
  EXPECT_TRUE(Contains(polar_bare.output, "--no-scan-context: only with --prepare cartesian"))
      << polar_bare.output;
}

}  // namespace
}  // namespace radarplace::client
