// radarplace-health-probe: asks a server's grpc.health.v1 service whether it serves,
// for container HEALTHCHECKs and exec probes. Exit 0 = SERVING, 1 = anything else.
//
// It links gRPC only (no protobuf messages, no radarplace libraries): the two health
// messages are one field each, so they are encoded by hand and sent through a
// generic stub, which keeps the probe small enough for a runtime image.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <sstream>
#include <string>
#include <vector>

#include "grpcpp/create_channel.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/byte_buffer.h"

namespace {

constexpr const char* kUsage =
    "usage: radarplace-health-probe [--target HOST:PORT] [--service NAME] [--tls-ca PEM]\n"
    "                               [--timeout S]\n\n"
    "Exits 0 when the server's grpc.health.v1 Check says SERVING for NAME (default: the\n"
    "whole server, \"\"; or radarplace.v1.MapService / radarplace.v1.EmbeddingService).\n"
    "Defaults: --target 127.0.0.1:50051, --timeout 3.\n";

// HealthCheckRequest { string service = 1; } — tag 0x0A, varint length, bytes.
std::string EncodeRequest(const std::string& service) {
  std::string out;
  if (service.empty()) return out;
  out.push_back('\x0A');
  size_t n = service.size();
  while (n >= 0x80) {
    out.push_back(static_cast<char>((n & 0x7F) | 0x80));
    n >>= 7;
  }
  out.push_back(static_cast<char>(n));
  return out + service;
}

// HealthCheckResponse { ServingStatus status = 1; } — tag 0x08, varint. Absent = 0.
int DecodeStatus(const std::string& bytes) {
  if (bytes.size() >= 2 && bytes[0] == '\x08') return static_cast<unsigned char>(bytes[1]) & 0x7F;
  return 0;
}

const char* StatusName(int status) {
  switch (status) {
    case 1: return "SERVING";
    case 2: return "NOT_SERVING";
    case 3: return "SERVICE_UNKNOWN";
    default: return "UNKNOWN";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string target = "127.0.0.1:50051", service, ca_path;
  double timeout_s = 3.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "radarplace-health-probe: %s expects a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--help" || arg == "-h") {
      std::printf("%s", kUsage);
      return 0;
    } else if (arg == "--target") {
      target = value();
    } else if (arg == "--service") {
      service = value();
    } else if (arg == "--tls-ca") {
      ca_path = value();
    } else if (arg == "--timeout") {
      timeout_s = std::atof(value().c_str());
    } else {
      std::fprintf(stderr, "radarplace-health-probe: unknown argument '%s'\n\n%s", arg.c_str(), kUsage);
      return 2;
    }
  }
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!ca_path.empty()) {
    std::ifstream in(ca_path);
    if (!in) {
      std::fprintf(stderr, "radarplace-health-probe: --tls-ca %s: cannot open\n", ca_path.c_str());
      return 2;
    }
    std::stringstream pem;
    pem << in.rdbuf();
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = pem.str();
    credentials = grpc::SslCredentials(ssl);
  }
  auto channel = grpc::CreateChannel(target, credentials);
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  const std::string encoded = EncodeRequest(service);
  grpc::Slice slice(encoded);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                 &response, [&done](grpc::Status status) { done.set_value(status); });
  const grpc::Status status = done.get_future().get();
  if (!status.ok()) {
    std::fprintf(stderr, "radarplace-health-probe: %s: %s (code %d)\n", target.c_str(),
                 status.error_message().c_str(), static_cast<int>(status.error_code()));
    return 1;
  }
  std::vector<grpc::Slice> slices;
  std::string bytes;
  if (response.Dump(&slices).ok()) {
    for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  const int serving = DecodeStatus(bytes);
  std::printf("%s %s: %s\n", target.c_str(), service.empty() ? "(server)" : service.c_str(),
              StatusName(serving));
  return serving == 1 ? 0 : 1;
}
