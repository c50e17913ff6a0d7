// Bearer tokens and roles on a server started with a tokens file; plaintext rules.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

constexpr char kVehicle[] = "vehicle-secret-123";
constexpr char kOperator[] = "operator-secret-456";

std::string WriteTokens() {
  std::string path = MakeTempDir("tokens") + "/tokens.txt";
  std::ofstream(path) << "# test tokens\n"
                      << kVehicle << " vehicle car-7\n"
                      << kOperator << " operator control-room\n";
  return path;
}

TEST(AuthRolesTest, VehicleLocalizesOperatorAlsoUploadsAndDeletes) {
  TestServerOptions options;
  options.tokens_file = WriteTokens();
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);

  UploadSpec spec;
  spec.token = "";
  EXPECT_EQ(UploadScans(t->map(), spec).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  spec.token = "not-a-known-token";
  EXPECT_EQ(UploadScans(t->map(), spec).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  spec.token = kVehicle;
  grpc::Status denied = UploadScans(t->map(), spec);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(denied.error_message().find("operator"), std::string::npos) << denied.error_message();
  spec.token = kOperator;
  ASSERT_TRUE(UploadScans(t->map(), spec).ok());

  v1::LocalizeResponse answer;
  EXPECT_EQ(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 1), &answer).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(t->map().LocalizeScan(Context(kVehicle).get(), LocalizeScanRequest("route-a", 1), &answer).ok());
  EXPECT_TRUE(t->map().LocalizeScan(Context(kOperator).get(), LocalizeScanRequest("route-a", 1), &answer).ok());

  {  // The stream is checked before its first message is read.
    auto context = Context();
    auto stream = t->map().LocalizeStream(context.get());
    stream->Write(LocalizeScanRequest("route-a", 1));
    stream->WritesDone();
    EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }

  v1::EmbedRequest embed;
  *embed.add_scans() = MakeScan(1, 1);
  v1::EmbedResponse embedded;
  EXPECT_EQ(t->embedding().Embed(Context().get(), embed, &embedded).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(t->embedding().Embed(Context(kVehicle).get(), embed, &embedded).ok());
  v1::ModelInfo info;
  EXPECT_TRUE(t->embedding().GetModelInfo(Context(kVehicle).get(), {}, &info).ok());

  v1::ListRoutesResponse listed;
  EXPECT_TRUE(t->map().ListRoutes(Context(kVehicle).get(), {}, &listed).ok());
  v1::DeleteRouteRequest del;
  del.set_route_id("route-a");
  v1::DeleteRouteResponse deleted;
  EXPECT_EQ(t->map().DeleteRoute(Context(kVehicle).get(), del, &deleted).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(t->map().DeleteRoute(Context(kOperator).get(), del, &deleted).ok());
}

TEST(AuthRolesTest, PlaintextWithoutTokensOnlyOnLoopback) {
  ServerOptions options;
  options.listen_address = "0.0.0.0:0";
  options.embedder = std::make_shared<FakeEmbedder>();
  options.map_service = false;
  options.allow_plaintext = true;
  auto refused = StartServer(options);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("loopback"), std::string::npos);

  // With tokens, plaintext may leave loopback only when asked for explicitly.
  options.tokens_file = WriteTokens();
  options.allow_plaintext = false;
  auto unasked = StartServer(options);
  ASSERT_FALSE(unasked.ok());
  EXPECT_EQ(unasked.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(unasked.status().message().find("--allow-plaintext"), std::string::npos)
      << unasked.status();
  options.allow_plaintext = true;
  auto with_tokens = StartServer(options);
  ASSERT_TRUE(with_tokens.ok()) << with_tokens.status();
  (*with_tokens)->Shutdown();

  options.tokens_file = "/nonexistent/tokens.txt";
  EXPECT_EQ(StartServer(options).status().code(), absl::StatusCode::kNotFound);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(AuthRolesTest, TlsServesWithTheCertificateAndRefusesPlaintextClients) {
  const std::string dir = MakeTempDir("tls");
  const std::string command =
      "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
      "-subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " +
      dir + "/key.pem -out " + dir + "/cert.pem > " + dir + "/openssl.log 2>&1";
  if (std::system(command.c_str()) != 0) GTEST_SKIP() << "openssl could not make a certificate";
  ServerOptions options;
  options.listen_address = "0.0.0.0:0";  // TLS without tokens may leave loopback (with a warning)
  options.embedder = std::make_shared<FakeEmbedder>();
  options.map_service = false;
  options.tls_cert_file = dir + "/cert.pem";
  options.tls_key_file = dir + "/key.pem";
  auto server = StartServer(options);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string target = "localhost:" + std::to_string((*server)->port());

  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadAll(dir + "/cert.pem");
  auto secure = v1::EmbeddingService::NewStub(grpc::CreateChannel(target, grpc::SslCredentials(ssl)));
  v1::ModelInfo info;
  ASSERT_TRUE(secure->GetModelInfo(Context().get(), {}, &info).ok());
  EXPECT_EQ(info.width(), 64u);

  auto plain = v1::EmbeddingService::NewStub(
      grpc::CreateChannel(target, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  EXPECT_FALSE(plain->GetModelInfo(&context, {}, &info).ok());
  (*server)->Shutdown();

  options.tls_key_file = dir + "/missing.pem";
  EXPECT_EQ(StartServer(options).status().code(), absl::StatusCode::kNotFound);
}

// Makes a CA, a server certificate and client certificates with openssl; false when
// openssl cannot (the test is then skipped).
bool MakeCertificates(const std::string& dir) {
  const std::string ec = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes ";
  const std::string log = " >> " + dir + "/openssl.log 2>&1";
  auto ca = [&](const std::string& name) {
    return "openssl req -x509 " + ec + "-days 1 -subj /CN=" + name + " -keyout " + dir + "/" +
           name + ".key -out " + dir + "/" + name + ".pem" + log;
  };
  auto signed_by = [&](const std::string& ca_name, const std::string& name,
                       const std::string& cn, const std::string& ext) {
    return "openssl req " + ec + "-subj /CN=" + cn + " -keyout " + dir + "/" + name +
           ".key -out " + dir + "/" + name + ".csr" + log + " && printf '" + ext + "\\n' > " +
           dir + "/" + name + ".ext && openssl x509 -req -in " + dir + "/" + name + ".csr -CA " +
           dir + "/" + ca_name + ".pem -CAkey " + dir + "/" + ca_name + ".key -CAcreateserial -days 1 -out " +
           dir + "/" + name + ".pem -extfile " + dir + "/" + name + ".ext" + log;
  };
  const std::string client_ext = "extendedKeyUsage=clientAuth";
  for (const std::string& command :
       {ca("fleet-ca"), ca("rogue-ca"),
        signed_by("fleet-ca", "server", "localhost",
                  "subjectAltName=DNS:localhost,IP:127.0.0.1"),
        signed_by("fleet-ca", "vehicle", "vehicle-7", client_ext),
        signed_by("fleet-ca", "ops", "ops-1", client_ext),
        signed_by("rogue-ca", "rogue", "ops-1", client_ext)}) {
    if (std::system(command.c_str()) != 0) return false;
  }
  return true;
}

TEST(AuthRolesTest, ClientCertificatesCarryRolesBesideTokens) {
  const std::string dir = MakeTempDir("mtls");
  if (!MakeCertificates(dir)) GTEST_SKIP() << "openssl could not make certificates";
  std::ofstream(dir + "/roles.txt") << "# fleet certificates\nvehicle-7 vehicle\nops-1 operator\n";
  std::ofstream(dir + "/tokens.txt") << "operator-token-0001 operator ops-desk\n";
  ServerOptions options;
  options.listen_address = "0.0.0.0:0";
  options.embedder = std::make_shared<FakeEmbedder>();
  options.data_dir = MakeTempDir("mtls-routes");
  options.tls_cert_file = dir + "/server.pem";
  options.tls_key_file = dir + "/server.key";
  options.tls_client_ca_file = dir + "/fleet-ca.pem";
  options.cert_roles_file = dir + "/roles.txt";
  options.tokens_file = dir + "/tokens.txt";
  auto server = StartServer(options);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string target = "localhost:" + std::to_string((*server)->port());
  auto stub = [&](const std::string& client) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = ReadAll(dir + "/fleet-ca.pem");
    if (!client.empty()) {
      ssl.pem_cert_chain = ReadAll(dir + "/" + client + ".pem");
      ssl.pem_private_key = ReadAll(dir + "/" + client + ".key");
    }
    return v1::MapService::NewStub(grpc::CreateChannel(target, grpc::SslCredentials(ssl)));
  };
  auto delete_route = [&](v1::MapService::Stub& map, const std::string& token) {
    v1::DeleteRouteRequest request;
    request.set_route_id("nothing-here");
    v1::DeleteRouteResponse response;
    auto context = Context(token);
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    return map.DeleteRoute(context.get(), request, &response);
  };
  // A vehicle certificate may read but not delete; an operator certificate may delete
  // (the route does not exist: NOT_FOUND, past authorisation).
  auto vehicle = stub("vehicle");
  v1::ListRoutesResponse listed;
  EXPECT_TRUE(vehicle->ListRoutes(Context().get(), {}, &listed).ok());
  grpc::Status denied = delete_route(*vehicle, "");
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(denied.error_message().find("certificate \"vehicle-7\""), std::string::npos)
      << denied.error_message();
  EXPECT_EQ(delete_route(*stub("ops"), "").error_code(), grpc::StatusCode::NOT_FOUND);
  // Without a certificate: the bearer token decides.
  auto anonymous = stub("");
  EXPECT_EQ(delete_route(*anonymous, "").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(delete_route(*anonymous, "operator-token-0001").error_code(),
            grpc::StatusCode::NOT_FOUND);
  // A certificate of another CA, whatever its name, does not get through the handshake.
  EXPECT_EQ(delete_route(*stub("rogue"), "").error_code(), grpc::StatusCode::UNAVAILABLE);
  (*server)->Shutdown();

  ServerOptions no_ca = options;
  no_ca.tls_client_ca_file.clear();
  auto refused = StartServer(no_ca);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("--cert-roles"), std::string::npos);
}

TEST(AuthRolesTest, OptionsAreChecked) {
  ServerOptions options;
  options.map_service = true;
  options.embedder = std::make_shared<FakeEmbedder>();
  auto missing_data = StartServer(options);
  ASSERT_FALSE(missing_data.ok());
  EXPECT_NE(missing_data.status().message().find("--data-dir"), std::string::npos);
  ServerOptions no_model;
  no_model.map_service = false;
  EXPECT_NE(StartServer(no_model).status().message().find("--model-dir"), std::string::npos);
  ServerOptions half_tls = options;
  half_tls.data_dir = MakeTempDir("tls");
  half_tls.tls_cert_file = "cert.pem";
  EXPECT_NE(StartServer(half_tls).status().message().find("--tls-key"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::server::testing
