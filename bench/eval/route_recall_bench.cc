// What a route's storage and search structure cost in recognition, on real families:
// a model embeds a map and a query foray once; the map's families go into route
// indices that differ only in how they store and search (exact flat, HNSW, IVF;
// compact families at each projection size given), and every index answers the same
// queries through RouteIndex::Search, as the map service does. Side by side per row:
// Recall@1 at the boundary (all / rpt / rev queries), Recall at 95 % precision
// (thresholding the best distance), search p50 / p99, build time and bytes per place.
//
//   route_recall_bench --model DIR --map FORAY --query FORAY --fit FORAY [--fit ...]
//                      [--dims 64,32] [--boundary 25] [--rank kl|cosine]
//                      [--distractors N [--distractor-seed S] [--distractor-cache FILE]]
// --fit forays (never the map or query) are embedded to fit each projection.
// --distractors adds N places made by the same model from scans of other simulated
// cities (bench/eval/distractor_families.h): a fleet-sized route in which only the
// world's own map places can be right. --dims "" skips the compact rows.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "bench/eval/distractor_families.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/embed_foray.h"
#include "lib/model/default_model.h"
#include "lib/model/embedder.h"
#include "lib/place/family_projection.h"
#include "lib/place/route_index.h"
#include "lib/radar/foray.h"
#include "lib/radar/ground_truth.h"

namespace {

using namespace radarplace;
using Clock = std::chrono::steady_clock;

struct Query {
  const float* mean;
  const float* var;
  int headings;
};

struct Truth {
  bool rpt = false, rev = false;  // a map place within the boundary, same / other heading
};

struct Result {
  double all = 0, rpt = 0, rev = 0, at_p95 = 0, p50_us = 0, p99_us = 0, bytes = 0, build_s = 0;
  std::vector<int64_t> best;  // per query: the top place, -1 when none
};

std::vector<Truth> Label(const radar::Foray& map, const radar::Foray& query, double boundary) {
  std::vector<Truth> truth(query.size());
  for (size_t q = 0; q < query.size(); ++q) {
    for (size_t m = 0; m < map.size(); ++m) {
      if (radar::PlanarDistance(query.poses()[q], map.poses()[m]) > boundary) continue;
      const double dh = std::fabs(radar::WrapAngle(query.poses()[q].yaw - map.poses()[m].yaw));
      (dh < M_PI / 2 ? truth[q].rpt : truth[q].rev) = true;
    }
  }
  return truth;
}

Result Evaluate(const place::RouteIndex& index, const eval::ForayEmbeddings& q,
                const radar::Foray& map, const radar::Foray& query,
                const std::vector<Truth>& truth, double boundary, place::Rerank rank) {
  place::SearchOptions o;
  o.top_k = 1;
  o.num_candidates = 50;
  o.rerank = rank;
  struct Answer {
    float distance;
    bool correct;
    bool has_truth;
  };
  std::vector<Answer> answers;
  std::vector<double> us;
  std::vector<int64_t> best_ids;
  int n_all = 0, n_rpt = 0, n_rev = 0, ok_all = 0, ok_rpt = 0, ok_rev = 0;
  for (int64_t i = 0; i < q.rows; ++i) {
    float best = INFINITY;
    int64_t best_id = -1;
    const auto t0 = Clock::now();
    for (int h = 0; h < q.views; ++h) {  // a place keeps its nearest view
      const int64_t row = i * q.views + h;
      auto r = index.Search(q.mean.data() + row * q.dim, q.variance.data() + row * q.dim, o);
      if (!r.ok() || r->empty()) continue;
      const float d = rank == place::Rerank::kKl ? (*r)[0].kl : (*r)[0].cosine_distance;
      if (d < best) best = d, best_id = (*r)[0].place_id;
    }
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    const bool has = truth[i].rpt || truth[i].rev;
    // Distractor places (ids past the map's) are never right.
    const bool correct = best_id >= 0 && best_id < static_cast<int64_t>(map.size()) &&
                         radar::PlanarDistance(query.poses()[i], map.poses()[best_id]) <= boundary;
    answers.push_back({best, correct, has});
    best_ids.push_back(best_id);
    if (!has) continue;
    ++n_all, ok_all += correct;
    if (truth[i].rpt) ++n_rpt, ok_rpt += correct;
    if (!truth[i].rpt && truth[i].rev) ++n_rev, ok_rev += correct;
  }
  Result r;
  r.best = std::move(best_ids);
  r.all = n_all ? double(ok_all) / n_all : 0;
  r.rpt = n_rpt ? double(ok_rpt) / n_rpt : 0;
  r.rev = n_rev ? double(ok_rev) / n_rev : 0;
  // Recall at 95 % precision: accept the best answers below a distance threshold.
  std::sort(answers.begin(), answers.end(),
            [](const Answer& a, const Answer& b) { return a.distance < b.distance; });
  int accepted = 0, right = 0;
  for (const Answer& a : answers) {
    ++accepted;
    right += a.correct;
    if (double(right) / accepted >= 0.95 && n_all > 0) r.at_p95 = std::max(r.at_p95, double(right) / n_all);
  }
  std::sort(us.begin(), us.end());
  r.p50_us = us.empty() ? 0 : us[us.size() / 2];
  r.p99_us = us.empty() ? 0 : us[std::min(us.size() - 1, us.size() * 99 / 100)];
  r.bytes = double(index.MemoryBytes()) / std::max<size_t>(1, index.size());
  return r;
}

std::vector<place::Place> MapPlaces(const eval::ForayEmbeddings& m, const radar::Foray& map,
                                    const bench::DistractorFamilies& distractors) {
  std::vector<place::Place> places(m.rows + distractors.rows);
  for (int64_t i = 0; i < m.rows; ++i) {
    const int64_t row = i * m.views;  // the map is stored as driven
    places[i].mean.assign(m.mean.begin() + row * m.dim, m.mean.begin() + (row + 1) * m.dim);
    places[i].variance.assign(m.variance.begin() + row * m.dim,
                              m.variance.begin() + (row + 1) * m.dim);
    places[i].timestamp_us = map.timestamps_us()[i];
    places[i].pose = map.poses()[i];
    places[i].run = "map";
  }
  for (int64_t j = 0; j < distractors.rows; ++j) {  // far from every query, other run
    place::Place& p = places[m.rows + j];
    p.mean.assign(distractors.mean.begin() + j * distractors.dim,
                  distractors.mean.begin() + (j + 1) * distractors.dim);
    p.variance.assign(distractors.variance.begin() + j * distractors.dim,
                      distractors.variance.begin() + (j + 1) * distractors.dim);
    p.timestamp_us = j;
    p.pose.x = 1e7 + static_cast<double>(j);
    p.run = "distractor";
  }
  return places;
}

void Print(const std::string& what, const Result& r, const Result& base) {
  // Same top place as exact flat search, over every query (right or wrong).
  size_t same = 0;
  for (size_t i = 0; i < r.best.size() && i < base.best.size(); ++i) same += r.best[i] == base.best[i];
  const double agree = base.best.empty() ? 0 : double(same) / base.best.size();
  std::printf("%-28s R@1 %5.1f %% (rpt %5.1f, rev %5.1f)  R@P95 %5.1f %%  Δ R@1 %+5.1f  "
              "top-1 = exact %5.1f %%  p50 %8.1f us  p99 %8.1f us (%5.1fx)  build %6.1f s  %6.0f B/place\n",
              what.c_str(), 100 * r.all, 100 * r.rpt, 100 * r.rev, 100 * r.at_p95,
              100 * (r.all - base.all), 100 * agree, r.p50_us, r.p99_us,
              r.p50_us > 0 ? base.p50_us / r.p50_us : 0.0, r.build_s, r.bytes);
  std::fflush(stdout);
}

int Fail(const std::string& m) {
  std::fprintf(stderr, "route_recall_bench: %s\n", m.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  ArgParser parser("route_recall_bench", "route storage/search vs recall on real families");
  parser.Option("model", "DIR", "model folder (default: the shipped model)")
      .Option("map", "FORAY", "teach foray", "", true)
      .Option("query", "FORAY", "query foray", "", true)
      .List("fit", "FORAY", "forays to fit the projections on", true)
      .Option("dims", "K,K", "projection sizes", "64,32")
      .Option("boundary", "M", "correct within this many metres", "25")
      .Option("rank", "ORDER", "kl or cosine", "kl")
      .Option("distractors", "N", "places from other cities added to the route", "0")
      .Option("distractor-seed", "S", "first city seed of the distractors", "900000")
      .Option("distractor-cache", "FILE", "read/write the distractor families here");
  if (auto code = parser.ParseOrExitCode(std::vector<std::string>(argv + 1, argv + argc))) {
    return *code;
  }
  auto boundary = parser.GetDouble("boundary");
  if (!boundary.ok()) return Fail("--boundary: expected metres");
  const place::Rerank rank =
      parser.Get("rank") == "cosine" ? place::Rerank::kCosine : place::Rerank::kKl;
  const std::string model_dir = parser.Has("model") ? parser.Get("model") : model::DefaultModelDir();
  auto embedder = model::LoadEmbedder(model_dir);
  if (!embedder.ok()) return Fail(std::string(embedder.status().message()));
  const model::ModelInfo& info = (*embedder)->info();

  auto map = radar::Foray::Open(parser.Get("map"));
  auto query = radar::Foray::Open(parser.Get("query"));
  if (!map.ok()) return Fail(std::string(map.status().message()));
  if (!query.ok()) return Fail(std::string(query.status().message()));
  if (!map->has_ground_truth() || !query->has_ground_truth()) return Fail("forays need ground truth");
  eval::EmbedForayOptions eo;
  eo.show_progress = false;
  auto me = eval::EmbedForay(*map, **embedder, eo);
  eo.search = eval::ServedQuerySearch(info);
  auto qe = eval::EmbedForay(*query, **embedder, eo);
  if (!me.ok()) return Fail(std::string(me.status().message()));
  if (!qe.ok()) return Fail(std::string(qe.status().message()));
  std::vector<float> fit_means;
  int64_t fit_rows = 0;
  for (const std::string& dir : parser.GetList("fit")) {
    auto f = radar::Foray::Open(dir);
    if (!f.ok()) return Fail(std::string(f.status().message()));
    auto e = eval::EmbedForay(*f, **embedder, eo);
    if (!e.ok()) return Fail(std::string(e.status().message()));
    fit_means.insert(fit_means.end(), e->mean.begin(), e->mean.end());
    fit_rows += e->rows * e->views;
  }
  int64_t n_distractors = 0;
  uint64_t distractor_seed = 0;
  if (!absl::SimpleAtoi(parser.Get("distractors"), &n_distractors) || n_distractors < 0) {
    return Fail("--distractors: expected a count >= 0, got '" + parser.Get("distractors") + "'");
  }
  if (!absl::SimpleAtoi(parser.Get("distractor-seed"), &distractor_seed)) {
    return Fail("--distractor-seed: expected an integer, got '" + parser.Get("distractor-seed") + "'");
  }
  bench::DistractorOptions dopt;
  dopt.count = n_distractors;
  dopt.first_seed = distractor_seed;
  if (parser.Has("distractor-cache")) dopt.cache = parser.Get("distractor-cache");
  auto distractors = bench::MakeDistractorFamilies(**embedder, dopt);
  if (!distractors.ok()) return Fail(std::string(distractors.status().message()));
  const auto truth = Label(*map, *query, *boundary);
  const auto places = MapPlaces(*me, *map, *distractors);
  std::printf("model %s (d = %d, %d heading(s)), map %zu places + %lld distractors, query %zu "
              "scans, %s ranking, boundary %.0f m, projections fit on %lld embeddings\n",
              info.model_id.c_str(), info.dim, info.query_headings, map->size(),
              static_cast<long long>(distractors->rows), query->size(),
              rank == place::Rerank::kKl ? "KL" : "cosine", *boundary,
              static_cast<long long>(fit_rows));

  double build_s = 0;  // of the last index built
  auto build = [&](place::RouteIndexOptions o) -> absl::StatusOr<place::RouteIndex> {
    const auto t0 = Clock::now();
    auto index = place::RouteIndex::Create(info.dim, o);
    if (!index.ok()) return index.status();
    if (auto s = index->AddBatch(places); !s.ok()) return s;
    index->Rebuild(o.search);  // IVF cells from the whole route
    build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return index;
  };
  auto evaluate = [&](const place::RouteIndex& index) {
    Result r = Evaluate(index, *qe, *map, *query, truth, *boundary, rank);
    r.build_s = build_s;
    return r;
  };
  place::RouteIndexOptions exact;
  auto flat = build(exact);
  if (!flat.ok()) return Fail(std::string(flat.status().message()));
  const Result base = evaluate(*flat);
  Print("exact, flat", base, base);
  for (place::SearchKind kind : {place::SearchKind::kHnsw, place::SearchKind::kIvf}) {
    place::RouteIndexOptions o;
    o.search.kind = kind;
    auto index = build(o);
    if (!index.ok()) return Fail(std::string(index.status().message()));
    Print(std::string("exact, ") + std::string(place::SearchKindName(kind)),
          evaluate(*index), base);
  }
  for (absl::string_view k : absl::StrSplit(parser.Get("dims"), ',', absl::SkipEmpty())) {
    int dim = 0;
    if (!absl::SimpleAtoi(k, &dim)) return Fail("--dims: expected integers");
    for (bool whiten : {false, true}) {
      auto projection =
          place::FamilyProjection::Fit(info.model_id, info.dim, fit_means.data(), fit_rows, {dim, whiten});
      if (!projection.ok()) return Fail(std::string(projection.status().message()));
      const double kept = projection->explained_variance();
      place::RouteIndexOptions o;
      o.model_id = info.model_id;
      o.projection = std::make_shared<const place::FamilyProjection>(std::move(*projection));
      for (place::SearchKind kind : {place::SearchKind::kFlat, place::SearchKind::kHnsw}) {
        o.search.kind = kind;
        auto index = build(o);
        if (!index.ok()) return Fail(std::string(index.status().message()));
        char label[96];
        std::snprintf(label, sizeof(label), "compact k=%d%s (%.0f%%), %s", dim, whiten ? "w" : "",
                      100 * kept, std::string(place::SearchKindName(kind)).c_str());
        Print(label, evaluate(*index), base);
      }
    }
  }
  return 0;
}
