// radarplace-client teach: a foray folder becomes a teach run of a route.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "client/cli/client_flags.h"
#include "client/cli/commands.h"
#include "client/foray_places.h"
#include "lib/common/progress.h"

namespace radarplace::client::cli {

int RunTeach(const std::vector<std::string>& args) {
  ArgParser parser("radarplace-client teach",
                   "Uploads every scan of a foray (with its ground-truth pose) as one teach run of "
                   "a route, streamed scan by scan. The route changes only when the whole upload "
                   "succeeds.");
  parser.Option("route", "ID", "route to add the run to (created if new)", "", true)
      .Option("foray", "DIR", "foray folder (Oxford or MulRan layout, with ground truth)", "", true)
      .Option("run-name", "NAME", "name of this teach run (default: the foray folder's name)")
      .Flag("replace", "replace the route instead of adding a run to it")
      .Flag("calibrate", "set the route's acceptance thresholds from this run (leave-one-out)")
      .Option("max-kl", "X", "explicit acceptance threshold on the KL divergence", "0")
      .Option("max-uncertainty", "X", "explicit acceptance threshold on the query variance", "0")
      .Option("every", "N", "upload one scan in N", "1")
      .Option("limit", "N", "upload at most N scans (0 = all)", "0");
  AddPreparationFlag(parser, "crop");
  AddConnectionFlags(parser);
  if (int rc = HandleParse(parser, parser.Parse(args)); rc >= 0) return rc;

  auto every = parser.GetInt("every");
  auto limit = parser.GetInt("limit");
  auto max_kl = parser.GetDouble("max-kl");
  auto max_unc = parser.GetDouble("max-uncertainty");
  if (!every.ok() || *every < 1) return Fail(absl::InvalidArgumentError("--every: expected N >= 1"));
  if (!limit.ok() || *limit < 0) return Fail(absl::InvalidArgumentError("--limit: expected N >= 0"));
  if (!max_kl.ok() || !max_unc.ok()) {
    return Fail(absl::InvalidArgumentError("--max-kl/--max-uncertainty: expected numbers"));
  }
  auto client = ClientFromFlags(parser);
  if (!client.ok()) return Fail(client.status());
  auto preparer = PreparerFromFlags(parser, **client);
  if (!preparer.ok()) return Fail(preparer.status());
  auto source = ForayPlaceSource::Open(parser.Get("foray"), **preparer, *every, *limit);
  if (!source.ok()) return Fail(source.status());

  v1::TeachRunHeader header;
  header.set_route_id(parser.Get("route"));
  std::string run_name = parser.Get("run-name");
  if (run_name.empty()) {
    std::string dir = parser.Get("foray");
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    run_name = dir.substr(dir.find_last_of('/') + 1);
  }
  header.set_run_name(run_name);
  header.set_replace(parser.GetBool("replace"));
  header.set_calibrate(parser.GetBool("calibrate"));
  header.mutable_thresholds()->set_max_kl(*max_kl);
  header.mutable_thresholds()->set_max_uncertainty(*max_unc);

  const std::string& shard = (*client)->ShardFor(header.route_id()).target();
  std::fprintf(stderr, "teach: route '%s' run '%s' on %s: %zu scans from %s, sent as %s\n",
               header.route_id().c_str(), run_name.c_str(), shard.c_str(), (*source)->size(),
               parser.Get("foray").c_str(), PreparationName((*preparer)->preparation()));
  Progress progress("teach", static_cast<int64_t>((*source)->size()), "scans");
  uint64_t bytes = 0;
  auto response = (*client)->UploadTeachRun(header, **source, [&](const UploadProgress& p) {
    bytes = p.bytes_sent;
    const double mb_s = progress.elapsed_s() > 0 ? p.bytes_sent / 1e6 / progress.elapsed_s() : 0;
    progress.Update(static_cast<int64_t>(p.places_sent),
                    absl::StrFormat("%.1f MB/s%s", mb_s,
                                    p.attempt > 1 ? absl::StrFormat(" (attempt %d)", p.attempt) : ""));
  });
  if (!response.ok()) {
    progress.Finish("failed");
    return Fail(response.status());
  }
  const double seconds = progress.elapsed_s();
  progress.Finish(absl::StrFormat("%.1f MB/s", seconds > 0 ? bytes / 1e6 / seconds : 0));
  const auto& route = response->route();
  std::printf("teach: added %llu places to route '%s' (now %llu places, %d runs, version %llu) "
              "in %.1f s; %.1f kB per scan sent\n",
              static_cast<unsigned long long>(response->places_added()), route.route_id().c_str(),
              static_cast<unsigned long long>(route.num_places()), route.runs_size(),
              static_cast<unsigned long long>(route.version()), seconds,
              (*source)->size() ? bytes / 1e3 / (*source)->size() : 0.0);
  if (route.thresholds().max_kl() > 0 || route.thresholds().max_uncertainty() > 0) {
    std::printf("teach: acceptance thresholds max_kl %.4g, max_uncertainty %.4g\n",
                route.thresholds().max_kl(), route.thresholds().max_uncertainty());
  }
  return 0;
}

}  // namespace radarplace::client::cli
