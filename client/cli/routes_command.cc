// radarplace-client routes list|show|delete.
#include <cstdio>
#include <ctime>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/cli/client_flags.h"
#include "client/cli/commands.h"
#include "google/protobuf/util/json_util.h"

namespace radarplace::client::cli {

namespace {

std::string ToJson(const google::protobuf::Message& message) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

std::string UnixMs(int64_t ms) {
  if (ms <= 0) return "-";
  std::time_t t = static_cast<std::time_t>(ms / 1000);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%SZ", std::gmtime(&t));
  return text;
}

void PrintRoute(const v1::RouteInfo& r, const std::string& shard) {
  std::printf("route %s   (shard %s)\n", r.route_id().c_str(), shard.c_str());
  std::printf("  model    %s (d=%u)\n", r.model_id().c_str(), r.dim());
  std::printf("  places   %llu in %d runs, version %llu\n",
              static_cast<unsigned long long>(r.num_places()), r.runs_size(),
              static_cast<unsigned long long>(r.version()));
  std::printf("  created  %s   updated %s\n", UnixMs(r.created_unix_ms()).c_str(),
              UnixMs(r.updated_unix_ms()).c_str());
  std::printf("  accept   max_kl %s   max_uncertainty %s\n",
              r.thresholds().max_kl() > 0 ? absl::StrFormat("%.4g", r.thresholds().max_kl()).c_str() : "none",
              r.thresholds().max_uncertainty() > 0
                  ? absl::StrFormat("%.4g", r.thresholds().max_uncertainty()).c_str() : "none");
  for (const auto& run : r.runs()) {
    std::printf("  run      %-24s %6llu places  %7.1f m  %.1f s\n", run.name().c_str(),
                static_cast<unsigned long long>(run.num_places()), run.length_m(),
                (run.last_timestamp_us() - run.first_timestamp_us()) / 1e6);
  }
}

}  // namespace

int RunRoutes(const std::vector<std::string>& args) {
  const std::string usage =
      "usage: radarplace-client routes list [options]\n"
      "       radarplace-client routes show <route> [options]\n"
      "       radarplace-client routes delete <route> [options]\n"
      "       radarplace-client routes placement [options]\n\n"
      "Route management. `list` asks every shard and says which shards hold each route\n"
      "(* = not where the shard map puts it); `show` reads from the route's shard, `delete`\n"
      "removes it from every replica; `placement` prints a placement file pinning every\n"
      "route where it is now (use it before adding or removing a shard).\n"
      "--help after the action lists options.\n";
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::fprintf(args.empty() ? stderr : stdout, "%s", usage.c_str());
    return args.empty() ? 2 : 0;
  }
  const std::string action = args[0];
  if (action != "list" && action != "show" && action != "delete" && action != "placement") {
    std::fprintf(stderr, "radarplace-client routes: unknown action '%s'\n\n%s", action.c_str(),
                 usage.c_str());
    return 2;
  }
  ArgParser parser("radarplace-client routes " + action,
                   action == "list"        ? "Lists the routes of every shard."
                   : action == "placement" ? "Prints a placement file of where every route is now."
                   : action == "show"      ? "Shows one route: model, places, runs, thresholds."
                                           : "Deletes a route and its places from every replica.");
  if (action == "show" || action == "delete") parser.Positional("route", "route id");
  parser.Flag("json", "print JSON instead of a table");
  AddConnectionFlags(parser);
  if (int rc = HandleParse(parser, parser.Parse(std::vector<std::string>(args.begin() + 1, args.end())));
      rc >= 0) {
    return rc;
  }
  auto client = ClientFromFlags(parser);
  if (!client.ok()) return Fail(client.status());
  const bool json = parser.GetBool("json");

  if (action == "list" || action == "placement") {
    RouteListing listing = (*client)->ListRoutes();
    if (action == "placement") {
      std::printf("# route_id   shard(s): where every route is now (radarplace-client routes placement)\n");
      for (const auto& r : listing.routes) {
        std::printf("%s %s\n", r.route.route_id().c_str(), absl::StrJoin(r.shards, " ").c_str());
      }
    } else if (json) {
      std::printf("[");
      for (size_t i = 0; i < listing.routes.size(); ++i) {
        const auto& r = listing.routes[i];
        std::printf("%s{\"shards\": [\"%s\"], \"misplaced\": %s, \"route\": %s}", i ? ",\n" : "\n",
                    absl::StrJoin(r.shards, "\", \"").c_str(), r.misplaced ? "true" : "false",
                    ToJson(r.route).c_str());
      }
      std::printf("]\n");
    } else {
      std::printf("%-28s %10s %5s %8s  %-24s %s\n", "ROUTE", "PLACES", "RUNS", "VERSION",
                  "SHARDS", "MODEL");
      bool any_misplaced = false;
      for (const auto& r : listing.routes) {
        any_misplaced = any_misplaced || r.misplaced;
        std::printf("%-28s %10llu %5d %8llu  %-24s %s\n",
                    (r.route.route_id() + (r.misplaced ? " *" : "")).c_str(),
                    static_cast<unsigned long long>(r.route.num_places()), r.route.runs_size(),
                    static_cast<unsigned long long>(r.route.version()),
                    absl::StrJoin(r.shards, ",").c_str(), r.route.model_id().c_str());
      }
      std::printf("%zu routes on %zu of %zu shards\n", listing.routes.size(),
                  (*client)->shards().shards().size() - listing.failures.size(),
                  (*client)->shards().shards().size());
      if (any_misplaced) {
        std::printf("* not on the shard(s) the shard map assigns: calls will not find it there. "
                    "Pin it (`routes placement` > FILE, then --placement FILE) or teach it again.\n");
      }
    }
    for (const auto& f : listing.failures) std::fprintf(stderr, "radarplace-client: %s\n", Explain(f).c_str());
    // Some shards down is a partial answer: say so in the exit code.
    return listing.failures.empty() ? 0 : 1;
  }
  const std::string route = parser.Get("route");
  if (action == "show") {
    auto info = (*client)->GetRoute(route);
    if (!info.ok()) return Fail(info.status());
    if (json) {
      std::printf("%s\n", ToJson(*info).c_str());
    } else {
      PrintRoute(*info, (*client)->ShardFor(route).target());
    }
    return 0;
  }
  auto deleted = (*client)->DeleteRoute(route);
  if (!deleted.ok()) return Fail(deleted.status());
  if (!*deleted) {
    return Fail(absl::NotFoundError(absl::StrCat("route '", route, "' does not exist on ",
                                                 (*client)->ShardFor(route).target(),
                                                 (*client)->shards().replication() > 1
                                                     ? " or its replicas" : "")));
  }
  std::vector<std::string> from;
  for (const Connection* c : (*client)->ReplicasFor(route)) from.push_back(c->target());
  std::printf("deleted route '%s' from %s\n", route.c_str(), absl::StrJoin(from, ", ").c_str());
  return 0;
}

}  // namespace radarplace::client::cli
