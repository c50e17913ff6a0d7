#include "lib/eval/report.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "lib/eval/figures.h"
#include "lib/eval/miss_breakdown.h"
#include "lib/eval/miss_detection.h"
#include "lib/eval/miss_figure.h"
#include "lib/eval/number_format.h"
#include "lib/eval/plot.h"

namespace radarplace::eval {
namespace {

absl::Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::trunc);
  if (!f) return absl::UnavailableError(absl::StrCat(path, ": cannot open for writing"));
  f << text;
  f.close();
  if (!f) return absl::DataLossError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

absl::Status MakeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat(dir, ": cannot create: ", ec.message()));
  return absl::OkStatus();
}

double RecallN(const Evaluation& e, Category c, int n) {
  const RecallAtNResult* r = e.RecallN(c);
  if (r == nullptr || r->recall.empty()) return 0;
  return r->recall[std::min<size_t>(n, r->recall.size()) - 1];
}

// How well the answer's distance and the query family's width tell a category's misses
// from its hits (nullopt: nothing to tell apart, or no families).
struct MissDetection {
  std::optional<double> by_distance, by_uncertainty;
};
MissDetection DetectMisses(const MethodResult& r, const std::vector<QueryOutcome>& outcomes) {
  MissDetection m;
  m.by_distance = MissDetectionAuroc(AnswerDistances(r.input(), outcomes), outcomes);
  if (!r.query_uncertainty.empty()) {
    m.by_uncertainty = MissDetectionAuroc(r.query_uncertainty, outcomes);
  }
  return m;
}

// One category's Recall@1 outcomes and how well its misses can be told apart.
struct CategoryOutcome {
  std::vector<QueryOutcome> outcomes;
  MissDetection detection;
};
// Every category's, in kAllCategories order. One evaluation's outputs (metrics.json,
// misses.csv, the miss maps, report.md) share one classification.
using CategoryOutcomes = std::vector<CategoryOutcome>;

CategoryOutcomes ClassifyEveryCategory(const MethodResult& r) {
  CategoryOutcomes out;
  for (Category c : kAllCategories) {
    CategoryOutcome o;
    o.outcomes = ClassifyRecallAtOne(r.input(), c, r.evaluation.options);
    o.detection = DetectMisses(r, o.outcomes);
    out.push_back(std::move(o));
  }
  return out;
}

const std::vector<QueryOutcome>& OutcomesOf(const CategoryOutcomes& outcomes, Category c) {
  return outcomes[static_cast<size_t>(c)].outcomes;
}

const MissDetection& DetectionOf(const CategoryOutcomes& outcomes, Category c) {
  return outcomes[static_cast<size_t>(c)].detection;
}

nlohmann::json AurocJson(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::string AurocText(const std::optional<double>& v) { return v ? Fixed3(*v) : "-"; }

absl::Status MetricsJson(const MethodResult& r, const CategoryOutcomes& outcomes,
                         const std::string& path) {
  const Evaluation& e = r.evaluation;
  nlohmann::json j;
  j["name"] = r.name;
  j["method"] = r.method;
  j["map"] = r.map_dir;
  j["query"] = r.query_dir;
  j["num_queries"] = r.query_poses.size();
  j["num_map"] = r.map_poses.size();
  j["boundaries_m"] = e.options.boundaries_m;
  j["recall_at_n_boundary_m"] = e.options.recall_at_n_boundary_m;
  j["precisions"] = e.options.precisions;
  j["rpt_max_heading_deg"] = e.options.rpt_max_heading_deg;
  j["seconds"] = r.seconds;
  for (Category c : kAllCategories) {
    const std::string cat = CategoryName(c);
    if (const RecallAtNResult* rn = e.RecallN(c)) {
      j["recall_at_n"][cat] = rn->recall;
      j["recall_at_n_queries"][cat] = rn->num_queries;
    }
    const MissBreakdown m =
        BreakDownMisses(OutcomesOf(outcomes, c), c, e.options.recall_at_n_boundary_m);
    j["recall_at_1_misses"][cat] = {{"misses", m.misses},
                                    {"answered_by_other_category", m.answered_by_other_category},
                                    {"answer_near", m.answer_near},
                                    {"answer_far", m.answer_far},
                                    {"at_truth_edge", m.at_truth_edge}};
    for (double b : e.options.boundaries_m) {
      const PrSummary* s = e.Pr(c, b);
      if (s == nullptr) continue;
      const std::string bk = NumberKey(b);
      for (size_t k = 0; k < e.options.precisions.size(); ++k) {
        j["recall_at_p"][cat][bk][PercentKey(e.options.precisions[k])] = s->recall_at_p[k];
      }
      j["f_scores"][cat][bk] = {{"f0.5", s->f0_5}, {"f1", s->f1}, {"f2", s->f2}};
      j["auc"][cat][bk] = s->auc;
      j["average_precision"][cat][bk] = s->average_precision;
      j["positives"][cat][bk] = s->num_positives;
    }
    const MissDetection& md = DetectionOf(outcomes, c);
    j["miss_detection_auroc"][cat] = {{"answer_distance", AurocJson(md.by_distance)},
                                      {"query_uncertainty", AurocJson(md.by_uncertainty)}};
  }
  return WriteText(path, j.dump(2) + "\n");
}

absl::Status MissesCsv(const MethodResult& r, const CategoryOutcomes& category_outcomes,
                       const std::string& path) {
  std::ostringstream out;
  out << "category,query_timestamp,outcome,answer_map_timestamp,answer_error_m,"
         "nearest_true_m\n";
  for (Category c : kAllCategories) {
    const std::vector<QueryOutcome>& outcomes = OutcomesOf(category_outcomes, c);
    for (size_t i = 0; i < outcomes.size(); ++i) {
      const QueryOutcome& o = outcomes[i];
      if (o.outcome == RecallAtOneOutcome::kNotCounted) continue;
      char error[32] = "", truth[32];
      if (o.answer >= 0) std::snprintf(error, sizeof error, "%.2f", o.answer_error_m);
      std::snprintf(truth, sizeof truth, "%.2f", o.nearest_truth_m);
      out << CategoryName(c) << ',' << r.query_timestamps[i] << ',' << OutcomeName(o.outcome)
          << ',' << (o.answer >= 0 ? std::to_string(r.map_timestamps[o.answer]) : "") << ','
          << error << ',' << truth << '\n';
    }
  }
  return WriteText(path, out.str());
}

absl::Status MethodFigures(const MethodResult& r, const CategoryOutcomes& outcomes,
                           const std::string& dir) {
  const Evaluation& e = r.evaluation;
  const MatrixInput in = r.input();
  const double b = e.options.recall_at_n_boundary_m;
  const double h = e.options.rpt_max_heading_deg;
  const std::string gt = absl::StrCat("ground truth (", NumberKey(b), " m)");
  if (auto s = WriteGroundTruthFigure(in, b, Category::kAll, h, gt, dir + "/ground_truth.png"); !s.ok()) return s;
  if (auto s = WriteGroundTruthFigure(in, b, Category::kRpt, h, gt + " rpt",
                                      dir + "/ground_truth_rpt.png"); !s.ok()) return s;
  if (auto s = WriteGroundTruthFigure(in, b, Category::kRev, h, gt + " rev",
                                      dir + "/ground_truth_rev.png"); !s.ok()) return s;
  if (auto s = WriteDistanceFigure(in, r.name + " distance", dir + "/distance_matrix.png"); !s.ok()) return s;
  // Recall@P = 80 %: the threshold with the best recall at precision ≥ 80 % (25 m).
  float t80 = -std::numeric_limits<float>::infinity();
  if (const PrSummary* s = e.Pr(Category::kAll, b)) {
    for (size_t k = 0; k < e.options.precisions.size(); ++k) {
      if (std::abs(e.options.precisions[k] - 0.8) < 1e-9 && std::isfinite(s->threshold_at_p[k])) {
        t80 = s->threshold_at_p[k];
      }
    }
  }
  if (auto s = WriteMatchFigure(in, MatchesAtThreshold(in, t80), b,
                                r.name + " matches at Recall@P=80%",
                                dir + "/matches_recall_at_p80.png"); !s.ok()) return s;
  if (auto s = WriteMatchFigure(in, MatchesTopN(in, 25), b, r.name + " matches at Recall@N=25",
                                dir + "/matches_recall_at_n25.png"); !s.ok()) return s;
  std::vector<NamedPr> prs;
  for (double bb : e.options.boundaries_m) {
    for (Category c : kAllCategories) {
      prs.push_back({absl::StrCat(CategoryName(c), " ", NumberKey(bb), "m"), e.Pr(c, bb)});
    }
  }
  if (auto s = WritePrFigure(prs, r.name + " precision-recall", dir + "/pr_curves.png"); !s.ok()) return s;
  std::vector<NamedRecallAtN> rns;
  for (Category c : kAllCategories) rns.push_back({CategoryName(c), e.RecallN(c)});
  if (auto s = WriteRecallAtNFigure(rns, absl::StrCat(r.name, " Recall@N (", NumberKey(b), " m)"),
                                    dir + "/recall_at_n.png");
      !s.ok()) {
    return s;
  }
  for (Category c : kAllCategories) {
    const std::string cat = CategoryName(c);
    if (auto s = WriteMissMapFigure(in, OutcomesOf(outcomes, c),
                                    absl::StrCat(r.name, " Recall@1 (", NumberKey(b), " m), ", cat,
                                                 " queries"),
                                    dir + "/misses_" + cat + ".png");
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::Status MethodReport(const MethodResult& r, const CategoryOutcomes& outcomes,
                          const std::string& path) {
  const Evaluation& e = r.evaluation;
  std::ostringstream md;
  md << "# Evaluation: " << r.name << " (" << r.method << ")\n\n"
     << "- map: `" << r.map_dir << "` (" << r.map_poses.size() << " scans)\n"
     << "- query: `" << r.query_dir << "` (" << r.query_poses.size() << " scans)\n"
     << "- Recall@N boundary " << NumberKey(e.options.recall_at_n_boundary_m)
     << " m; PR boundaries";
  for (double b : e.options.boundaries_m) md << " " << NumberKey(b) << " m";
  md << "; rpt when |Δyaw| < " << NumberKey(e.options.rpt_max_heading_deg) << "°\n"
     << "- time: " << Fixed3(r.seconds) << " s\n";
  for (const std::string& n : r.notes) md << "- " << n << "\n";
  md << "\n";
  md << "Recall and Recall@P in %. Recall@N counts only queries with a true map scan ("
     << "all " << (e.RecallN(Category::kAll) ? e.RecallN(Category::kAll)->num_queries : 0)
     << ", rpt " << (e.RecallN(Category::kRpt) ? e.RecallN(Category::kRpt)->num_queries : 0)
     << ", rev " << (e.RecallN(Category::kRev) ? e.RecallN(Category::kRev)->num_queries : 0)
     << " queries).\n\n";
  for (double b : e.options.boundaries_m) {
    md << "## Precision-recall at " << NumberKey(b) << " m\n\n| category | positives |";
    for (double p : e.options.precisions) md << " R@P" << PercentKey(p) << " |";
    md << " F0.5 | F1 | F2 | AUC | AP |\n|---|---:|";
    for (size_t k = 0; k < e.options.precisions.size() + 5; ++k) md << "---:|";
    md << "\n";
    for (Category c : kAllCategories) {
      const PrSummary* s = e.Pr(c, b);
      if (s == nullptr) continue;
      md << "| " << CategoryName(c) << " | " << s->num_positives << " |";
      for (double v : s->recall_at_p) md << " " << Percent2(v) << " |";
      md << " " << Fixed3(s->f0_5) << " | " << Fixed3(s->f1) << " | " << Fixed3(s->f2) << " | "
         << Fixed3(s->auc) << " | " << Fixed3(s->average_precision) << " |\n";
    }
    md << "\n";
  }
  md << "## Recall@N at " << NumberKey(e.options.recall_at_n_boundary_m) << " m\n\n| category |";
  for (int n : {1, 2, 5, 10, 15, 20, 25}) md << " R@" << n << " |";
  md << "\n|---|";
  for (int k = 0; k < 7; ++k) md << "---:|";
  md << "\n";
  for (Category c : kAllCategories) {
    md << "| " << CategoryName(c) << " |";
    for (int n : {1, 2, 5, 10, 15, 20, 25}) md << " " << Percent2(RecallN(e, c, n)) << " |";
    md << "\n";
  }
  const double rb = e.options.recall_at_n_boundary_m;
  md << "\n## Recall@1 misses at " << NumberKey(rb) << " m\n\n"
     << "Each miss is one of: answered with a true place of the category the split masks (a "
        "pass driven the other way: the vehicle was localised), an answer within "
     << NumberKey(2 * rb) << " m, or an answer farther away. The last column counts the misses whose "
        "nearest true place of the category is over "
     << NumberKey(rb / 2) << " m away.\n\n"
     << "| category | queries | misses | other category's pass | within " << NumberKey(2 * rb)
     << " m | farther | nearest truth over " << NumberKey(rb / 2) << " m |\n"
     << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (Category c : kAllCategories) {
    const MissBreakdown m = BreakDownMisses(OutcomesOf(outcomes, c), c, rb);
    md << "| " << CategoryName(c) << " | " << m.queries << " | " << m.misses << " | "
       << m.answered_by_other_category << " | " << m.answer_near << " | " << m.answer_far << " | "
       << m.at_truth_edge << " |\n";
  }
  md << "\nEvery counted query's outcome is in `misses.csv`; `misses_<category>.png` shows "
        "where they are.\n";
  md << "\n## Telling misses from hits\n\n"
     << "The area under the ROC curve of each score as a detector of a category's Recall@1 "
        "misses (0.5: no information, 1: every miss scores above every hit): the answer's "
        "distance, which acceptance thresholds, and the query family's width (mean variance "
        "of the as-driven family), which the uncertainty gate thresholds.\n\n"
     << "| category | answer distance | query family width |\n|---|---:|---:|\n";
  for (Category c : kAllCategories) {
    const MissDetection& m = DetectionOf(outcomes, c);
    md << "| " << CategoryName(c) << " | " << AurocText(m.by_distance) << " | "
       << AurocText(m.by_uncertainty) << " |\n";
  }
  md << "\n## Figures\n\n";
  for (const char* f : {"ground_truth", "ground_truth_rpt", "ground_truth_rev", "distance_matrix",
                        "matches_recall_at_p80", "matches_recall_at_n25", "pr_curves",
                        "recall_at_n", "misses_all", "misses_rpt", "misses_rev"}) {
    md << "![" << f << "](" << f << ".png)\n";
  }
  return WriteText(path, md.str());
}

}  // namespace

absl::Status WriteMatchesCsv(const MethodResult& r, const std::string& path, int top_n) {
  std::ostringstream out;
  out << "query_timestamp,rank,map_timestamp,distance\n";
  const MatrixInput in = r.input();
  const auto top = TopMatches(in, top_n);
  const int64_t nm = in.num_map();
  for (size_t i = 0; i < top.size(); ++i) {
    for (size_t k = 0; k < top[i].size(); ++k) {
      const int64_t j = top[i][k];
      char d[32];
      std::snprintf(d, sizeof d, "%.9g", r.distances[i * nm + j]);
      out << r.query_timestamps[i] << ',' << (k + 1) << ',' << r.map_timestamps[j] << ',' << d
          << '\n';
    }
  }
  return WriteText(path, out.str());
}

std::string MetricsTable(const std::vector<const MethodResult*>& results, double boundary_m) {
  if (results.empty()) return "";
  const EvalOptions& o = results[0]->evaluation.options;
  std::ostringstream t;
  t << "| method | R@1 | R@5 | R@10 | R@25 |";
  for (double p : o.precisions) t << " R@P" << PercentKey(p) << " |";
  t << " F0.5 | F1 | F2 | AUC | rpt R@1 | rev R@1 | rpt AUC | rev AUC |\n|---|";
  for (size_t k = 0; k < 4 + o.precisions.size() + 8; ++k) t << "---:|";
  t << "\n";
  for (const MethodResult* r : results) {
    const Evaluation& e = r->evaluation;
    const PrSummary* all = e.Pr(Category::kAll, boundary_m);
    const PrSummary* rpt = e.Pr(Category::kRpt, boundary_m);
    const PrSummary* rev = e.Pr(Category::kRev, boundary_m);
    t << "| " << r->name << " | " << Percent2(RecallN(e, Category::kAll, 1)) << " | "
      << Percent2(RecallN(e, Category::kAll, 5)) << " | " << Percent2(RecallN(e, Category::kAll, 10))
      << " | " << Percent2(RecallN(e, Category::kAll, 25)) << " |";
    for (size_t k = 0; k < o.precisions.size(); ++k) {
      t << " " << (all ? Percent2(all->recall_at_p[k]) : "-") << " |";
    }
    t << " " << (all ? Fixed3(all->f0_5) : "-") << " | " << (all ? Fixed3(all->f1) : "-") << " | "
      << (all ? Fixed3(all->f2) : "-") << " | " << (all ? Fixed3(all->auc) : "-") << " | "
      << Percent2(RecallN(e, Category::kRpt, 1)) << " | " << Percent2(RecallN(e, Category::kRev, 1))
      << " | " << (rpt ? Fixed3(rpt->auc) : "-") << " | " << (rev ? Fixed3(rev->auc) : "-") << " |\n";
  }
  return t.str();
}

absl::Status WriteMetricsJson(const MethodResult& r, const std::string& path) {
  return MetricsJson(r, ClassifyEveryCategory(r), path);
}

absl::Status WriteEvalOutputs(const MethodResult& r, const std::string& dir) {
  if (auto s = MakeDir(dir); !s.ok()) return s;
  const CategoryOutcomes outcomes = ClassifyEveryCategory(r);
  if (auto s = MetricsJson(r, outcomes, dir + "/metrics.json"); !s.ok()) return s;
  if (auto s = WriteMatchesCsv(r, dir + "/matches.csv"); !s.ok()) return s;
  if (auto s = MissesCsv(r, outcomes, dir + "/misses.csv"); !s.ok()) return s;
  if (auto s = MethodFigures(r, outcomes, dir); !s.ok()) return s;
  return MethodReport(r, outcomes, dir + "/report.md");
}

absl::Status WriteAblationOutputs(const std::vector<const MethodResult*>& results,
                                  const std::string& dir, const std::string& preamble) {
  if (auto s = MakeDir(dir); !s.ok()) return s;
  if (results.empty()) return absl::InvalidArgumentError("ablation: no results");
  const EvalOptions& o = results[0]->evaluation.options;
  const double b = o.recall_at_n_boundary_m;
  std::vector<std::string> names;
  for (const MethodResult* r : results) names.push_back(r->name);

  BarChart rp{absl::StrCat("Recall@P (", NumberKey(b), " m)"), "Recall@P (%)", {}, names, {}, 100};
  for (double p : o.precisions) rp.groups.push_back(absl::StrCat("P=", PercentKey(p), "%"));
  BarChart rn{absl::StrCat("Recall@N (", NumberKey(b), " m)"), "Recall@N (%)",
              {"N=1", "N=5", "N=10", "N=25"}, names, {}, 100};
  BarChart fs{absl::StrCat("F-scores (", NumberKey(b), " m)"), "F", {"F0.5", "F1", "F2"}, names, {}, 1};
  BarChart auc{"PR AUC", "AUC", {}, names, {}, 1};
  for (double bb : o.boundaries_m) auc.groups.push_back(absl::StrCat(NumberKey(bb), " m"));
  BarChart dec{"Recall@1 by loop-closure type", "Recall@1 (%)", {"all", "rpt", "rev"}, names, {}, 100};
  for (const MethodResult* r : results) {
    const Evaluation& e = r->evaluation;
    const PrSummary* s = e.Pr(Category::kAll, b);
    std::vector<double> v;
    for (size_t k = 0; k < o.precisions.size(); ++k) v.push_back(s ? 100 * s->recall_at_p[k] : 0);
    rp.values.push_back(v);
    rn.values.push_back({100 * RecallN(e, Category::kAll, 1), 100 * RecallN(e, Category::kAll, 5),
                         100 * RecallN(e, Category::kAll, 10), 100 * RecallN(e, Category::kAll, 25)});
    fs.values.push_back({s ? s->f0_5 : 0, s ? s->f1 : 0, s ? s->f2 : 0});
    std::vector<double> a;
    for (double bb : o.boundaries_m) a.push_back(e.Pr(Category::kAll, bb) ? e.Pr(Category::kAll, bb)->auc : 0);
    auc.values.push_back(a);
    dec.values.push_back({100 * RecallN(e, Category::kAll, 1), 100 * RecallN(e, Category::kRpt, 1),
                          100 * RecallN(e, Category::kRev, 1)});
  }
  for (const auto& [chart, file] : std::vector<std::pair<const BarChart*, std::string>>{
           {&rp, "ablation_recall_at_p.png"}, {&rn, "ablation_recall_at_n.png"},
           {&fs, "ablation_f_scores.png"}, {&auc, "ablation_auc.png"},
           {&dec, "ablation_decomposition.png"}}) {
    if (auto s = WriteBarChart(*chart, dir + "/" + file); !s.ok()) return s;
  }
  std::vector<NamedPr> prs;
  std::vector<NamedRecallAtN> rns;
  for (const MethodResult* r : results) {
    prs.push_back({r->name, r->evaluation.Pr(Category::kAll, b)});
    rns.push_back({r->name, r->evaluation.RecallN(Category::kAll)});
  }
  if (auto s = WritePrFigure(prs, absl::StrCat("precision-recall (", NumberKey(b), " m)"),
                             dir + "/ablation_pr_curves.png"); !s.ok()) return s;
  if (auto s = WriteRecallAtNFigure(rns, absl::StrCat("Recall@N (", NumberKey(b), " m)"),
                                    dir + "/ablation_recall_at_n_curves.png"); !s.ok()) return s;
  std::ostringstream md;
  md << "# Ablation\n\n" << preamble << "\n";
  for (double bb : o.boundaries_m) {
    md << "## Boundary " << NumberKey(bb) << " m (Recall@N always at " << NumberKey(b) << " m)\n\n"
       << MetricsTable(results, bb) << "\n";
  }
  md << "Recall values in %, F-scores and AUC in [0, 1].\n\n## Figures\n\n";
  for (const char* f : {"ablation_recall_at_p", "ablation_recall_at_n", "ablation_f_scores",
                        "ablation_auc", "ablation_decomposition", "ablation_pr_curves",
                        "ablation_recall_at_n_curves"}) {
    md << "![" << f << "](" << f << ".png)\n";
  }
  return WriteText(dir + "/ablation.md", md.str());
}

}  // namespace radarplace::eval
