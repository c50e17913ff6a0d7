// radarplace-client loadtest: a bounded load test of LocalizeScan callers, or (--streams)
// of vehicles each holding a LocalizeStream open and sending scans at a fixed rate.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "client/cli/client_flags.h"
#include "client/cli/commands.h"
#include "client/load_test.h"
#include "lib/radar/foray.h"

namespace radarplace::client::cli {
namespace {

// A flag with a wrong value: the message names it, exit code 2 as for other usage errors.
int Usage(const std::string& message) {
  std::fprintf(stderr, "radarplace-client loadtest: %s\n", message.c_str());
  return 2;
}

}  // namespace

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
      .Option("streams", "N", "vehicles, each a LocalizeStream replaying the foray "
                              "(0 = unary LocalizeScan calls), 1..5000", "0")
      .Option("stream-hz", "HZ", "scans per second per vehicle", "4")
      .Option("send", "WHAT", "scans, or families (embedded once up front through the "
                              "EmbeddingService; measures the map service alone)",
              "scans")
      .Option("server-pid", "PID", "a local server to sample for CPU and RSS (0 = none)", "0")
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
    return Usage("--concurrency: expected 1..256");
  if (!duration.ok() || *duration < 0.1 || *duration > 3600)
    return Usage("--duration: expected 0.1..3600 seconds");
  if (!rate.ok() || *rate < 0) return Usage("--rate: expected >= 0");
  if (!scans.ok() || *scans < 1 || *scans > 4096)
    return Usage("--scans: expected 1..4096");
  if (!top_k.ok() || *top_k < 1 || *top_k > 100)
    return Usage("--top-k: expected 1..100");
  if (!samples.ok() || *samples < 0 || *samples > 256)
    return Usage("--samples: expected 0..256");
  auto streams = parser.GetInt("streams");
  auto stream_hz = parser.GetDouble("stream-hz");
  auto server_pid = parser.GetInt("server-pid");
  const std::string send = parser.Get("send");
  if (!streams.ok() || *streams < 0 || *streams > 5000)
    return Usage("--streams: expected 0..5000");
  if (!stream_hz.ok() || !(*stream_hz > 0) || *stream_hz > 100)
    return Usage("--stream-hz: expected (0, 100]");
  if (!server_pid.ok() || *server_pid < 0)
    return Usage("--server-pid: expected a process id");
  if (send != "scans" && send != "families")
    return Usage("--send: expected scans or families, got '" + send + "'");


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

  // Unary calls: scans spread over the whole foray. Streams: a contiguous stretch, so
  // each vehicle drives it as recorded.
  std::vector<v1::Scan> wire;
  const size_t count = std::min<size_t>(*scans, foray->size());
  for (size_t k = 0; k < count; ++k) {
    auto scan = foray->ReadScan(*streams > 0 ? k : k * foray->size() / count);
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
  test.streams = static_cast<int>(*streams);
  test.stream_hz = *stream_hz;
  test.server_pid = *server_pid;
  std::vector<StreamItem> items(wire.size());
  if (send == "families") {
    auto families = (*client)->Embed(wire, test.samples);
    if (!families.ok()) return Fail(families.status());
    for (size_t i = 0; i < items.size(); ++i) {
      items[i].embedding = std::move((*families)[i]);
      items[i].has_embedding = true;
    }
  } else {
    for (size_t i = 0; i < items.size(); ++i) items[i].scan = std::move(wire[i]);
  }
  const char* what = send == "families" ? "families" : PreparationName((*preparer)->preparation());
  LoadTestReport report;
  if (test.streams > 0) {
    std::fprintf(stderr, "loadtest: %d vehicles at %.2f Hz for %.1f s against route '%s' on %s "
                         "(%zu %s)\n",
                 test.streams, test.stream_hz, test.duration_s, route.c_str(),
                 (*client)->ShardFor(route).target().c_str(), items.size(), what);
    report = RunStreamLoadTest(**client, items, test);
  } else {
    std::fprintf(stderr, "loadtest: %d workers for %.1f s against route '%s' on %s (%zu %s)\n",
                 test.concurrency, test.duration_s, route.c_str(),
                 (*client)->ShardFor(route).target().c_str(), items.size(), what);
    report = RunLoadTest(**client, items, test);
  }
  if (parser.GetBool("json")) {
    std::printf("%s\n", LoadTestReportJson(report).c_str());
  } else {
    std::printf("%s", LoadTestReportText(report).c_str());
  }
  // Every call failing means the test measured nothing: say so in the exit code.
  return report.ok == 0 ? 1 : 0;
}

}  // namespace radarplace::client::cli
