// The server with a real model folder (written by `radarplace train`) and real forays
// (written by `radarplace simulate`), in-process and as the radarplace-server binary.
// Needs RADARPLACE_TEST_MODEL_DIR and RADARPLACE_TEST_FORAY (real_model_test.sh makes
// both); skipped without them.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <optional>
#include <thread>

#include "client/scan_preparation.h"
#include "lib/model/embedder.h"
#include "lib/radar/foray.h"
#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

struct Fixture {
  std::string model_dir;
  std::string foray_dir;
};

std::optional<Fixture> FindFixture() {
  const char* model = std::getenv("RADARPLACE_TEST_MODEL_DIR");
  const char* foray = std::getenv("RADARPLACE_TEST_FORAY");
  if (model == nullptr || foray == nullptr) return std::nullopt;
  return Fixture{model, foray};
}

std::vector<radar::PolarScan> ReadScans(const std::string& dir, int count) {
  auto foray = radar::Foray::Open(dir);
  EXPECT_TRUE(foray.ok()) << foray.status();
  std::vector<radar::PolarScan> scans;
  if (!foray.ok()) return scans;
  for (size_t i = 0; i < foray->size() && static_cast<int>(scans.size()) < count; i += 2) {
    auto scan = foray->ReadScan(i);
    EXPECT_TRUE(scan.ok()) << scan.status();
    if (scan.ok()) scans.push_back(std::move(*scan));
  }
  return scans;
}

grpc::Status Upload(v1::MapService::Stub& stub, const std::vector<radar::PolarScan>& scans) {
  auto context = Context();
  v1::UploadTeachRunResponse response;
  auto writer = stub.UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id("sim");
  header.mutable_header()->set_run_name("map");
  writer->Write(header);
  for (size_t i = 0; i < scans.size(); ++i) {
    v1::UploadTeachRunRequest m;
    m.mutable_place()->mutable_pose()->set_x_m(static_cast<double>(i));
    *m.mutable_place()->mutable_scan()->mutable_polar() = client::ToWirePolar(scans[i]);
    writer->Write(m);
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST(RealModelTest, EmbedsPreparedScansAlikeAndLocalizes) {
  auto fixture = FindFixture();
  if (!fixture) GTEST_SKIP() << "set RADARPLACE_TEST_MODEL_DIR and RADARPLACE_TEST_FORAY";
  ServerOptions options;
  options.model_dir = fixture->model_dir;
  options.data_dir = MakeTempDir("real");
  auto server = StartServer(options);
  ASSERT_TRUE(server.ok()) << server.status();
  auto channel = grpc::CreateChannel((*server)->target(), grpc::InsecureChannelCredentials());
  auto embed = v1::EmbeddingService::NewStub(channel);
  auto map = v1::MapService::NewStub(channel);
  v1::ModelInfo info;
  ASSERT_TRUE(embed->GetModelInfo(Context().get(), {}, &info).ok());
  auto reference = model::LoadEmbedder(fixture->model_dir);
  ASSERT_TRUE(reference.ok()) << reference.status();
  EXPECT_EQ(info.model_id(), (*reference)->info().model_id);
  EXPECT_EQ(static_cast<int>(info.dim()), (*reference)->info().dim);

  auto scans = ReadScans(fixture->foray_dir, 12);
  ASSERT_EQ(scans.size(), 12u);
  // Whole, cropped and vehicle-converted scans embed alike (deterministic embeddings).
  v1::EmbedRequest request;
  request.set_deterministic_only(true);
  for (auto preparation : {client::Preparation::kPolar, client::Preparation::kCropped,
                           client::Preparation::kCartesian}) {
    auto prepared = client::ScanPreparer(preparation, info).Prepare(scans[3]);
    ASSERT_TRUE(prepared.ok()) << prepared.status();
    *request.add_scans() = *prepared;
  }
  v1::EmbedResponse response;
  ASSERT_TRUE(embed->Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 3);
  for (int k = 1; k < 3; ++k) {
    double dot = 0;
    for (int d = 0; d < response.embeddings(0).deterministic_size(); ++d) {
      dot += response.embeddings(0).deterministic(d) * response.embeddings(k).deterministic(d);
    }
    EXPECT_GT(dot, k == 1 ? 0.99999 : 0.999) << "preparation " << k;
  }

  // Families from the service, uploaded as precomputed embeddings, then queried with
  // themselves: each must find its own place first at (near) zero KL.
  // Cropped scans, a few per request: 12 whole Oxford scans would exceed the 8 MiB limit.
  client::ScanPreparer cropper(client::Preparation::kCropped, info);
  v1::EmbedResponse embedded;
  for (size_t first = 0; first < scans.size(); first += 4) {
    v1::EmbedRequest families;
    for (size_t i = first; i < std::min(scans.size(), first + 4); ++i) {
      auto prepared = cropper.Prepare(scans[i]);
      ASSERT_TRUE(prepared.ok()) << prepared.status();
      *families.add_scans() = *prepared;
    }
    v1::EmbedResponse part;
    grpc::Status status = embed->Embed(Context().get(), families, &part);
    ASSERT_TRUE(status.ok()) << status.error_message();
    for (auto& e : *part.mutable_embeddings()) *embedded.add_embeddings() = std::move(e);
  }
  ASSERT_EQ(embedded.embeddings_size(), 12);
  EXPECT_EQ(embedded.embeddings(0).samples(), static_cast<uint32_t>((*reference)->info().default_samples));
  {
    auto context = Context();
    v1::UploadTeachRunResponse uploaded;
    auto writer = map->UploadTeachRun(context.get(), &uploaded);
    v1::UploadTeachRunRequest header;
    header.mutable_header()->set_route_id("families");
    header.mutable_header()->set_run_name("map");
    writer->Write(header);
    for (const auto& e : embedded.embeddings()) {
      v1::UploadTeachRunRequest m;
      *m.mutable_place()->mutable_embedding() = e;
      writer->Write(m);
    }
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
  }
  for (int i : {2, 5, 9}) {
    v1::LocalizeRequest localize;
    localize.set_route_id("families");
    *localize.mutable_embedding() = embedded.embeddings(i);
    v1::LocalizeResponse answer;
    ASSERT_TRUE(map->LocalizeScan(Context().get(), localize, &answer).ok());
    EXPECT_EQ(answer.candidates(0).place_index(), static_cast<uint64_t>(i));
    EXPECT_NEAR(answer.candidates(0).kl_divergence(), 0.0, 1e-3);
    EXPECT_EQ(answer.candidates(0).timestamp_us(), scans[i].timestamp_us);
  }

  // Raw scans: embedded in the server with fresh dropout masks, ranked by KL; the
  // nearest places are then re-ranked with Scan Context, KL · exp(W · sc), and the rest
  // follow in KL order.
  ASSERT_TRUE(Upload(*map, scans).ok());
  v1::LocalizeRequest localize;
  localize.set_route_id("sim");
  localize.set_top_k(12);
  *localize.mutable_scan()->mutable_polar() = client::ToWirePolar(scans[5]);
  v1::LocalizeResponse answer;
  ASSERT_TRUE(map->LocalizeScan(Context().get(), localize, &answer).ok());
  ASSERT_EQ(answer.candidates_size(), 12);
  const ScanContextRerank rerank = ServerOptions().scan_context_rerank;
  ASSERT_EQ(rerank.candidates, 10);
  auto reranked = [&](int r) {
    const v1::Candidate& c = answer.candidates(r);
    return c.kl_divergence() * std::exp(rerank.weight * c.scan_context_distance());
  };
  for (int r = 0; r < 12; ++r) {
    EXPECT_EQ(answer.candidates(r).scan_context_compared(), r < rerank.candidates) << r;
  }
  for (int r = 1; r < rerank.candidates; ++r) {
    EXPECT_LE(reranked(r - 1), reranked(r) * (1 + 1e-5)) << r;
  }
  for (int r = rerank.candidates + 1; r < 12; ++r) {
    EXPECT_LE(answer.candidates(r - 1).kl_divergence(), answer.candidates(r).kl_divergence());
  }
  EXPECT_EQ(answer.candidates(0).place_index(), 5u);  // the scan itself
  EXPECT_NEAR(answer.candidates(0).scan_context_distance(), 0.0, 1e-6);
  EXPECT_GT(answer.query_uncertainty(), 0.0);  // MC dropout spreads the family
  (*server)->Shutdown();
}

pid_t Spawn(const std::vector<std::string>& args) {
  pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

TEST(RealModelTest, BinaryServesUntilSigtermAndKeepsRoutesAcrossRestarts) {
  auto fixture = FindFixture();
  if (!fixture) GTEST_SKIP() << "set RADARPLACE_TEST_MODEL_DIR and RADARPLACE_TEST_FORAY";
  const std::string binary = std::string(RADARPLACE_BINARY_DIR) + "/server/radarplace-server";
  const std::string data_dir = MakeTempDir("binary");
  auto scans = ReadScans(fixture->foray_dir, 6);
  for (int round = 0; round < 2; ++round) {
    const std::string target = "127.0.0.1:" + std::to_string(FreePort());
    pid_t pid = Spawn({binary, "--listen", target, "--model-dir", fixture->model_dir, "--data-dir",
                       data_dir, "--log-level", "warn", "--grace-s", "5"});
    ASSERT_GT(pid, 0);
    auto channel = grpc::CreateChannel(target, grpc::InsecureChannelCredentials());
    ASSERT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(60)));
    auto map = v1::MapService::NewStub(channel);
    v1::ListRoutesResponse listed;
    for (int attempt = 0; attempt < 200; ++attempt) {  // UNAVAILABLE while loading
      listed.Clear();
      if (map->ListRoutes(Context().get(), {}, &listed).ok()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (round == 0) {
      EXPECT_EQ(listed.routes_size(), 0);
      ASSERT_TRUE(Upload(*map, scans).ok());
    } else {
      ASSERT_EQ(listed.routes_size(), 1);  // reloaded from --data-dir
      EXPECT_EQ(listed.routes(0).num_places(), scans.size());
    }
    kill(pid, SIGTERM);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
}

}  // namespace
}  // namespace radarplace::server::testing
