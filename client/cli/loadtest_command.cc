// radarplace-client loadtest: a bounded LocalizeScan load test.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "client/cli/client_flags.h"
#include "client/cli/commands.h"
#include "client/load_test.h"
#include "lib/radar/foray.h"

namespace radarplace::client::cli {

int RunLoadTest(const std::vector<std::string>& args) {
  ArgParser parser("radarplace-client loadtest",
                   "Runs N concurrent LocalizeScan callers against a route for a fixed time and "
                   "stops by itself; prints throughput, latency p50/p90/p99/max and errors by "
                   "status code. Calls are not retried, so every error is counted.");
  parser.Option("route", "ID", "route to localize against", "", true)
      .Option("foray", "DIR", "foray whose scans are sent (cycled)", "", true)
      .Option("concurrency", "N", "calls in flight (workers), 1..256", "4")
      .Option("duration", "S", "seconds to run, 0.1..3600", "10")
      .Option("rate", "QPS", "offered load, calls per second (0 = as fast as the workers go)", "0")
      .Option("scans", "N", "distinct scans to prepare up front and cycle", "32")
      .Option("top-k", "K", "candidates per call", "5")
      .Option("samples", "T", "MC-dropout passes per query (0 = model default)", "0")
      .Flag("json", "print the report as JSON on stdout");
  AddPreparationFlag(parser, "crop");
  AddConnectionFlags(parser);
  if (int rc = HandleParse(parser, parser.Parse(args)); rc >= 0) return rc;
  auto concurrency = parser.GetInt("concurrency");
  auto duration = parser.GetDouble("duration");
  auto rate = parser.GetDouble("rate");
  auto scans = parser.GetInt("scans");
  auto top_k = parser.GetInt("top-k");
  auto samples = parser.GetInt("samples");
  if (!concurrency.ok() || *concurrency < 1 || *concurrency > 256)
    return Fail(absl::InvalidArgumentError("--concurrency: expected 1..256"));
  if (!duration.ok() || *duration < 0.1 || *duration > 3600)
    return Fail(absl::InvalidArgumentError("--duration: expected 0.1..3600 seconds"));
  if (!rate.ok() || *rate < 0) return Fail(absl::InvalidArgumentError("--rate: expected >= 0"));
  if (!scans.ok() || *scans < 1 || *scans > 4096)
    return Fail(absl::InvalidArgumentError("--scans: expected 1..4096"));
  if (!top_k.ok() || *top_k < 1 || *top_k > 100)
    return Fail(absl::InvalidArgumentError("--top-k: expected 1..100"));
  if (!samples.ok() || *samples < 0 || *samples > 256)
    return Fail(absl::InvalidArgumentError("--samples: expected 0..256"));

  auto options = ClientOptionsFromFlags(parser);
  if (!options.ok()) return Fail(options.status());
  options->connection.retry.max_attempts = 1;  // count errors, do not hide them
  auto client = RadarplaceClient::Create(*options);
  if (!client.ok()) return Fail(client.status());
  const std::string route = parser.Get("route");
  if (auto info = (*client)->GetRoute(route); !info.ok()) return Fail(info.status());
  auto preparer = PreparerFromFlags(parser, **client);
  if (!preparer.ok()) return Fail(preparer.status());
  auto foray = radar::Foray::Open(parser.Get("foray"));
  if (!foray.ok()) return Fail(foray.status());

  // Spread the prepared scans over the whole foray.
  std::vector<v1::Scan> wire;
  const size_t count = std::min<size_t>(*scans, foray->size());
  for (size_t k = 0; k < count; ++k) {
    auto scan = foray->ReadScan(k * foray->size() / count);
    if (!scan.ok()) return Fail(scan.status());
    auto prepared = (*preparer)->Prepare(*scan);
    if (!prepared.ok()) return Fail(prepared.status());
    wire.push_back(std::move(*prepared));
  }
  LoadTestOptions test;
  test.route_id = route;
  test.concurrency = static_cast<int>(*concurrency);
  test.duration_s = *duration;
  test.rate_qps = *rate;
  test.top_k = static_cast<uint32_t>(*top_k);
  test.samples = static_cast<uint32_t>(*samples);
  std::fprintf(stderr, "loadtest: %d workers for %.1f s against route '%s' on %s (%zu scans, %s)\n",
               test.concurrency, test.duration_s, route.c_str(),
               (*client)->ShardFor(route).target().c_str(), wire.size(),
               PreparationName((*preparer)->preparation()));
  const LoadTestReport report = RunLoadTest(**client, wire, test);
  if (parser.GetBool("json")) {
    std::printf("%s\n", LoadTestReportJson(report).c_str());
  } else {
    std::printf("%s", LoadTestReportText(report).c_str());
  }
  // Every call failing means the test measured nothing: say so in the exit code.
  return report.ok == 0 ? 1 : 0;
}

}  // namespace radarplace::client::cli
