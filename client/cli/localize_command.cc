// radarplace-client localize: every scan of a foray against a route, as a vehicle
// would send them (unary calls, or one LocalizeStream with a bounded window).
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "absl/strings/str_format.h"
#include "client/cli/client_flags.h"
#include "client/cli/commands.h"
#include "client/foray_places.h"
#include "client/latency_recorder.h"
#include "client/recall_summary.h"
#include "lib/common/progress.h"
#include "lib/radar/foray.h"
#include "nlohmann/json.hpp"

namespace radarplace::client::cli {

namespace {

struct Row {
  bool done = false;
  v1::LocalizeResponse response;
  double latency_s = 0;
  absl::Status status;
};

void WriteCsv(std::ofstream& out, size_t index, const radar::Foray& foray, const Row& row) {
  const auto& r = row.response;
  out << index << ',' << foray.timestamps_us()[index] << ',' << (r.accepted() ? 1 : 0) << ',';
  if (r.candidates_size() > 0) {
    const auto& c = r.candidates(0);
    out << c.place_index() << ',' << c.run_name() << ',' << c.timestamp_us() << ','
        << absl::StrFormat("%.3f,%.3f,%.5f,%.6g,%.6g", c.pose().x_m(), c.pose().y_m(),
                           c.pose().yaw_rad(), c.kl_divergence(), c.cosine_distance());
  } else {
    out << ",,,,,,,";
  }
  out << ',' << absl::StrFormat("%.6g,%.3f", r.query_uncertainty(), row.latency_s * 1e3) << ',';
  if (foray.has_ground_truth()) {
    const auto& q = foray.poses()[index];
    out << absl::StrFormat("%.3f,%.3f,%.5f", q.x, q.y, q.yaw) << ',';
    if (r.candidates_size() > 0) {
      radar::Pose2D m{r.candidates(0).pose().x_m(), r.candidates(0).pose().y_m(), 0};
      out << absl::StrFormat("%.3f", radar::PlanarDistance(q, m));
    }
  } else {
    out << ",,,";
  }
  std::string reason = r.reason();
  for (char& ch : reason) if (ch == ',' || ch == '\n') ch = ';';
  out << ',' << reason << ',';
  if (r.has_estimate()) {
    const auto& e = r.estimate();
    out << e.place_index() << ','
        << absl::StrFormat("%.3f,%.3f,%.4f,", e.pose().x_m(), e.pose().y_m(), e.confidence())
        << v1::TrackState_Name(e.state()) << ','
        << (e.direction() == v1::TRACK_DIRECTION_AGAINST ? "against" : "with");
  } else {
    out << ",,,,,";
  }
  // The query view that found the best candidate (heading and lateral search).
  if (r.candidates_size() > 0) {
    out << ',' << r.candidates(0).query_quarter_turns() << ','
        << absl::StrFormat("%.2f", r.candidates(0).query_lateral_offset_m()) << ',';
    if (r.candidates(0).scan_context_compared()) {
      out << absl::StrFormat("%.4f", r.candidates(0).scan_context_distance());
    }
  } else {
    out << ",,,";
  }
  out << '\n';
}

}  // namespace

int RunLocalize(const std::vector<std::string>& args) {
  ArgParser parser("radarplace-client localize",
                   "Localizes every scan of a foray against a route and writes one CSV row per "
                   "scan. With ground truth in the foray it prints Recall@1 at 25 m (all, rpt = "
                   "same heading as the teach run, rev = another heading) and the acceptance rate.");
  parser.Option("route", "ID", "route to localize against", "", true)
      .Option("foray", "DIR", "query foray folder", "", true)
      .Option("out", "CSV", "per-scan matches (best candidate, distances, latency)", "matches.csv")
      .Flag("stream", "one LocalizeStream session (a vehicle's way) instead of unary calls")
      .Option("window", "N", "scans in flight at most on the stream", "8")
      .Option("rate", "HZ", "send at most this many scans per second (a radar: 4; 0 = unpaced)", "0")
      .Flag("odometry", "stream: send each scan's distance and heading change since the "
                        "previous one, from the foray's ground truth (as a vehicle's odometry)")
      .Option("map-foray", "DIR", "the teach foray: exact rpt/rev denominators for Recall@1")
      .Option("top-k", "K", "candidates per scan", "5")
      .Option("samples", "T", "MC-dropout passes per query (0 = model default)", "0")
      .Option("every", "N", "localize one scan in N", "1")
      .Option("limit", "N", "localize at most N scans (0 = all)", "0")
      .Option("summary-json", "FILE", "also write the summary as JSON");
  AddPreparationFlag(parser, "crop");
  AddConnectionFlags(parser);
  if (int rc = HandleParse(parser, parser.Parse(args)); rc >= 0) return rc;
  auto window = parser.GetInt("window");
  auto rate = parser.GetDouble("rate");
  auto top_k = parser.GetInt("top-k");
  auto samples = parser.GetInt("samples");
  auto every = parser.GetInt("every");
  auto limit = parser.GetInt("limit");
  if (!window.ok() || *window < 1 || *window > 1024)
    return Fail(absl::InvalidArgumentError("--window: expected 1..1024"));
  if (!rate.ok() || *rate < 0) return Fail(absl::InvalidArgumentError("--rate: expected >= 0"));
  if (!top_k.ok() || *top_k < 1 || *top_k > 100)
    return Fail(absl::InvalidArgumentError("--top-k: expected 1..100"));
  if (!samples.ok() || *samples < 0 || *samples > 256)
    return Fail(absl::InvalidArgumentError("--samples: expected 0..256"));
  if (!every.ok() || *every < 1) return Fail(absl::InvalidArgumentError("--every: expected >= 1"));
  if (!limit.ok() || *limit < 0) return Fail(absl::InvalidArgumentError("--limit: expected >= 0"));

  auto foray = radar::Foray::Open(parser.Get("foray"));
  if (!foray.ok()) return Fail(foray.status());
  std::vector<radar::Pose2D> map_poses;
  if (!parser.Get("map-foray").empty()) {
    auto map = radar::Foray::Open(parser.Get("map-foray"));
    if (!map.ok()) return Fail(map.status());
    map_poses = map->poses();
  }
  auto client = ClientFromFlags(parser);
  if (!client.ok()) return Fail(client.status());
  const std::string route = parser.Get("route");
  // Fail early and clearly on an unknown route or a bad token.
  if (auto info = (*client)->GetRoute(route); !info.ok()) return Fail(info.status());
  auto preparer = PreparerFromFlags(parser, **client);
  if (!preparer.ok()) return Fail(preparer.status());

  std::vector<size_t> indices;
  for (size_t i = 0; i < foray->size(); i += *every) {
    if (*limit > 0 && indices.size() >= static_cast<size_t>(*limit)) break;
    indices.push_back(i);
  }
  std::vector<Row> rows(indices.size());
  LatencyRecorder latency;
  uint64_t bytes_sent = 0, bytes_received = 0;
  const bool stream = parser.GetBool("stream");
  const bool odometry = parser.GetBool("odometry");
  if (odometry && !stream) return Fail(absl::InvalidArgumentError("--odometry: only with --stream"));
  if (odometry && !foray->has_ground_truth()) {
    return Fail(absl::InvalidArgumentError("--odometry: " + parser.Get("foray") + " has no ground truth to take it from"));
  }
  std::fprintf(stderr, "localize: %zu scans of %s against route '%s' on %s (%s, sent as %s)\n",
               indices.size(), parser.Get("foray").c_str(), route.c_str(),
               (*client)->ShardFor(route).target().c_str(),
               stream ? absl::StrFormat("stream, window %d", *window).c_str() : "unary calls",
               PreparationName((*preparer)->preparation()));
  Progress progress("localize", static_cast<int64_t>(indices.size()), "scans");
  const auto start = std::chrono::steady_clock::now();
  auto pace = [&](size_t k) {
    if (*rate > 0) {
      std::this_thread::sleep_until(start + std::chrono::microseconds(
                                                static_cast<int64_t>(k * 1e6 / *rate)));
    }
  };
  absl::Status failure;
  size_t done = 0;
  if (stream) {
    auto session = (*client)->OpenLocalizeSession(route, static_cast<int>(*window),
                                                  static_cast<uint32_t>(*top_k),
                                                  static_cast<uint32_t>(*samples));
    absl::Status receive_status;
    std::thread receiver([&] {
      for (size_t k = 0; k < indices.size(); ++k) {
        auto result = session->Receive();
        if (!result.ok()) {
          receive_status = result.status();
          return;
        }
        rows[k].done = true;
        rows[k].response = std::move(result->response);
        rows[k].latency_s = result->latency_s;
        latency.Add(result->latency_s);
        bytes_sent += result->request_bytes;
        bytes_received += result->response_bytes;
        progress.Update(static_cast<int64_t>(k + 1));
      }
    });
    for (size_t k = 0; k < indices.size() && failure.ok(); ++k) {
      auto scan = foray->ReadScan(indices[k]);
      if (!scan.ok()) { failure = scan.status(); break; }
      auto wire = (*preparer)->Prepare(*scan);
      if (!wire.ok()) { failure = wire.status(); break; }
      pace(k);
      absl::Status sent;
      if (odometry && k > 0 && foray->has_ground_truth()) {
        const radar::Pose2D& a = foray->poses()[indices[k - 1]];
        const radar::Pose2D& b = foray->poses()[indices[k]];
        v1::Odometry motion;
        motion.set_distance_m(radar::PlanarDistance(a, b));
        motion.set_yaw_change_rad(std::remainder(b.yaw - a.yaw, 2 * M_PI));
        motion.set_has_yaw_change(true);
        sent = session->Send(*wire, motion);
      } else {
        sent = session->Send(*wire);
      }
      if (!sent.ok()) failure = sent;
    }
    absl::Status finished = session->Finish();
    receiver.join();
    if (failure.ok()) failure = !receive_status.ok() ? receive_status : finished;
    for (const auto& r : rows) done += r.done;
  } else {
    v1::LocalizeRequest request;
    request.set_route_id(route);
    request.set_top_k(static_cast<uint32_t>(*top_k));
    request.set_samples(static_cast<uint32_t>(*samples));
    for (size_t k = 0; k < indices.size(); ++k) {
      auto scan = foray->ReadScan(indices[k]);
      if (!scan.ok()) { failure = scan.status(); break; }
      auto wire = (*preparer)->Prepare(*scan);
      if (!wire.ok()) { failure = wire.status(); break; }
      *request.mutable_scan() = std::move(*wire);
      pace(k);
      const auto t0 = std::chrono::steady_clock::now();
      size_t sent = 0, received = 0;
      auto response = (*client)->LocalizeScan(request, &sent, &received);
      if (!response.ok()) { failure = response.status(); break; }
      rows[k].done = true;
      rows[k].latency_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rows[k].response = std::move(*response);
      latency.Add(rows[k].latency_s);
      bytes_sent += sent;
      bytes_received += received;
      ++done;
      progress.Update(static_cast<int64_t>(k + 1));
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.Finish(failure.ok() ? "done" : "failed");

  std::ofstream csv(parser.Get("out"));
  if (!csv) return Fail(absl::PermissionDeniedError(parser.Get("out") + ": cannot write"));
  csv << "query_index,query_timestamp_us,accepted,place_index,run_name,teach_timestamp_us,"
         "teach_x_m,teach_y_m,teach_yaw_rad,kl_divergence,cosine_distance,query_uncertainty,"
         "latency_ms,query_x_m,query_y_m,query_yaw_rad,distance_m,reason,estimate_place_index,"
         "estimate_x_m,estimate_y_m,estimate_confidence,estimate_state,estimate_direction,"
         "query_quarter_turns,query_lateral_offset_m,scan_context_distance\n";
  std::vector<QueryOutcome> outcomes;
  // The stream's sequence estimates (when the server sent them), scored the same way.
  std::vector<QueryOutcome> estimates;
  bool have_estimates = false;
  for (size_t k = 0; k < rows.size(); ++k) {
    if (!rows[k].done) continue;
    WriteCsv(csv, indices[k], *foray, rows[k]);
    if (foray->has_ground_truth()) {
      QueryOutcome o;
      o.query = foray->poses()[indices[k]];
      o.accepted = rows[k].response.accepted();
      if (rows[k].response.candidates_size() > 0) {
        const auto& p = rows[k].response.candidates(0).pose();
        o.best = radar::Pose2D{p.x_m(), p.y_m(), p.yaw_rad()};
      }
      QueryOutcome e = o;
      if (rows[k].response.has_estimate()) {
        have_estimates = true;
        // Scored like a candidate, by the place's teach pose: the estimate's yaw is turned
        // by pi when the vehicle drives against the teach run.
        const auto& estimate = rows[k].response.estimate();
        const auto& p = estimate.pose();
        const double turn = estimate.direction() == v1::TRACK_DIRECTION_AGAINST ? M_PI : 0.0;
        e.best = radar::Pose2D{p.x_m(), p.y_m(), std::remainder(p.yaw_rad() - turn, 2 * M_PI)};
        o.accepted = false;  // acceptance belongs to the estimate on a tracked stream
      }
      outcomes.push_back(o);
      estimates.push_back(e);
    }
  }
  csv.close();

  // Which query view found each scan's best candidate: how much the server's heading and
  // lateral search did (a road driven the other way, or in another lane than the teach
  // run). A view may be both turned and moved sideways.
  int as_driven = 0, turned = 0, sideways = 0, answered = 0;
  for (const Row& row : rows) {
    if (!row.done || row.response.candidates_size() == 0) continue;
    const v1::Candidate& best = row.response.candidates(0);
    ++answered;
    turned += best.query_quarter_turns() != 0;
    sideways += best.query_lateral_offset_m() != 0;
    as_driven += best.query_quarter_turns() == 0 && best.query_lateral_offset_m() == 0;
  }
  const LatencySummary lat = latency.Summarize();
  std::printf("localize: %zu of %zu scans in %.1f s (%.1f scans/s), matches in %s\n", done,
              indices.size(), wall_s, wall_s > 0 ? done / wall_s : 0.0, parser.Get("out").c_str());
  std::printf("latency: p50 %.1f ms  p90 %.1f ms  p99 %.1f ms  max %.1f ms\n", lat.p50_s * 1e3,
              lat.p90_s * 1e3, lat.p99_s * 1e3, lat.max_s * 1e3);
  std::printf("bytes per scan: %.0f sent, %.0f received (%s)\n",
              done ? static_cast<double>(bytes_sent) / done : 0.0,
              done ? static_cast<double>(bytes_received) / done : 0.0,
              PreparationName((*preparer)->preparation()));
  if (answered > 0) {
    std::printf("best candidate's query view: as driven %.1f %%; turned %.1f %%, moved sideways "
                "%.1f %% (either or both)\n",
                100.0 * as_driven / answered, 100.0 * turned / answered, 100.0 * sideways / answered);
  }
  RecallSummary recall, sequence_recall;
  if (!outcomes.empty()) {
    recall = SummarizeRecall(outcomes, map_poses);
    if (have_estimates) {
      sequence_recall = SummarizeRecall(estimates, map_poses);
      std::printf("single scan  %s\n", FormatRecall(recall, false).c_str());
      std::printf("sequence     %s\n", FormatRecall(sequence_recall).c_str());
    } else {
      std::printf("%s\n", FormatRecall(recall).c_str());
    }
  } else {
    std::printf("no ground truth in %s: Recall@1 not computed\n", parser.Get("foray").c_str());
  }
  if (!parser.Get("summary-json").empty()) {
    nlohmann::json j;
    j["route_id"] = route;
    j["scans"] = indices.size();
    j["localized"] = done;
    j["stream"] = stream;
    j["prepare"] = PreparationName((*preparer)->preparation());
    j["wall_s"] = wall_s;
    j["latency_ms"] = {{"p50", lat.p50_s * 1e3}, {"p90", lat.p90_s * 1e3},
                       {"p99", lat.p99_s * 1e3}, {"max", lat.max_s * 1e3}};
    j["bytes_per_scan"] = {{"sent", done ? bytes_sent / done : 0},
                           {"received", done ? bytes_received / done : 0}};
    if (answered > 0) {
      j["best_view_share"] = {{"as_driven", static_cast<double>(as_driven) / answered},
                              {"turned", static_cast<double>(turned) / answered},
                              {"lateral", static_cast<double>(sideways) / answered}};
    }
    if (!outcomes.empty()) {
      j["recall_at_1"] = {{"all", recall.all.recall()}, {"rpt", recall.rpt.recall()},
                          {"rev", recall.rev.recall()}};
      j["eligible"] = {{"all", recall.all.eligible}, {"rpt", recall.rpt.eligible},
                       {"rev", recall.rev.eligible}};
      j["exact_denominators"] = recall.exact_denominators;
      const RecallSummary& accepting = have_estimates ? sequence_recall : recall;
      j["acceptance_rate"] = accepting.acceptance_rate();
      j["accepted_precision"] =
          accepting.accepted ? static_cast<double>(accepting.accepted_correct) / accepting.accepted : 0.0;
      if (have_estimates) {
        j["sequence_recall_at_1"] = {{"all", sequence_recall.all.recall()},
                                     {"rpt", sequence_recall.rpt.recall()},
                                     {"rev", sequence_recall.rev.recall()}};
      }
    }
    std::ofstream(parser.Get("summary-json")) << j.dump(2) << "\n";
  }
  if (!failure.ok()) return Fail(failure);
  return 0;
}

}  // namespace radarplace::client::cli
