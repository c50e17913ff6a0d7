// radarplace-vehicle: what a vehicle does once per radar sweep, in the fewest lines —
// read a scan, prepare it on board as the model's Cartesian image (16 kB instead of a
// 1.5 MB polar sweep), send it, and print where the map says the vehicle is.
//
//   radarplace-vehicle --target HOST:PORT --route ID --foray DIR [--index N]
//                      [--token T] [--prepare polar|crop|cartesian] [--deadline S]
//
// Exit 0 with the best match printed (or the usage, for --help), 1 when the server
// cannot answer (the error names the call, the target and the gRPC code), 2 on a usage
// error (no arguments included).
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "client/radarplace_client.h"
#include "client/scan_preparation.h"
#include "lib/radar/foray.h"

namespace rc = radarplace::client;

namespace {

constexpr char kUsage[] =
    "usage: radarplace-vehicle --target HOST:PORT --route ID --foray DIR [--index N]\n"
    "                          [--token T] [--prepare polar|crop|cartesian] [--deadline S]\n"
    "Localizes scan N (default 0) of the foray DIR against route ID and prints the\n"
    "best match: place, teach pose, KL divergence and whether it was accepted.\n";

int Usage(const char* problem) {
  if (problem == nullptr) {  // asked for
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::fprintf(stderr, "radarplace-vehicle: %s\n%s", problem, kUsage);
  return 2;
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "radarplace-vehicle: %s\n", status.ToString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> flags = {
      {"index", "0"}, {"prepare", "cartesian"}, {"deadline", "5"}};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") return Usage(nullptr);
    if (arg.rfind("--", 0) != 0 || i + 1 >= argc) return Usage(("bad argument " + arg).c_str());
    flags[arg.substr(2)] = argv[++i];
  }
  for (const char* required : {"target", "route", "foray"}) {
    if (flags[required].empty()) return Usage((std::string("--") + required + " is required").c_str());
  }
  char* end = nullptr;
  const long index = std::strtol(flags["index"].c_str(), &end, 10);
  if (*end != '\0' || index < 0) return Usage("--index: expected a scan number >= 0");
  const double deadline_s = std::strtod(flags["deadline"].c_str(), &end);
  if (*end != '\0' || !(deadline_s > 0)) return Usage("--deadline: expected seconds > 0");
  auto preparation = rc::ParsePreparation(flags["prepare"]);
  if (!preparation.ok()) return Usage(std::string(preparation.status().message()).c_str());

  auto foray = radarplace::radar::Foray::Open(flags["foray"]);
  if (!foray.ok()) return Fail(foray.status());
  if (static_cast<size_t>(index) >= foray->size()) return Usage("--index: past the foray's last scan");
  auto scan = foray->ReadScan(static_cast<size_t>(index));
  if (!scan.ok()) return Fail(scan.status());

  rc::ClientOptions options;
  options.map_targets = {flags["target"]};
  options.connection.token = flags["token"];
  // A vehicle gives up early and retries briefly: the next sweep comes in 250 ms and
  // supersedes this one. (A loaded test machine needs a longer --deadline.)
  options.connection.deadline_s = deadline_s;
  options.connection.retry.max_attempts = 3;
  auto client = rc::RadarplaceClient::Create(options);
  if (!client.ok()) return Fail(client.status());
  // The model's geometry tells the vehicle how to prepare scans; ask once per session.
  auto model = (*client)->GetModelInfo();
  if (!model.ok()) return Fail(model.status());
  rc::ScanPreparer preparer(*preparation, *model);
  auto wire = preparer.Prepare(*scan);
  if (!wire.ok()) return Fail(wire.status());

  radarplace::v1::LocalizeRequest request;
  request.set_route_id(flags["route"]);
  request.set_top_k(3);
  *request.mutable_scan() = std::move(*wire);
  size_t sent = 0;
  auto response = (*client)->LocalizeScan(request, &sent);
  if (!response.ok()) return Fail(response.status());

  // The timestamp is the server's echo of the scan's, so it shows which scan was answered.
  std::printf("scan %ld at %lld us, sent %zu bytes (%s) to %s, model %s\n", index,
              static_cast<long long>(response->query_timestamp_us()), sent,
              rc::PreparationName(*preparation), flags["target"].c_str(),
              response->model_id().c_str());
  if (response->candidates_size() == 0) {
    std::printf("route %s: no match (%s)\n", response->route_id().c_str(),
                response->reason().c_str());
    return 0;
  }
  const auto& best = response->candidates(0);
  std::printf("route %s: place %llu of run %s at x %.2f m, y %.2f m, yaw %.3f rad, kl %.4g, %s\n",
              response->route_id().c_str(), static_cast<unsigned long long>(best.place_index()),
              best.run_name().c_str(), best.pose().x_m(), best.pose().y_m(),
              best.pose().yaw_rad(), best.kl_divergence(),
              response->accepted() ? "accepted" : ("not accepted: " + response->reason()).c_str());
  return 0;
}
