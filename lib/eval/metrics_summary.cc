#include "lib/eval/metrics_summary.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/eval/metrics.h"
#include "lib/eval/number_format.h"
#include "lib/eval/paired_outcomes.h"

namespace radarplace::eval {
namespace {

// The category keys, as the writer (report.cc) names them.
const char* CategoryKey(int c) { return CategoryName(kAllCategories[c]); }

// The value at `keys` under `j`, or nullptr; `where` receives the dotted path.
const nlohmann::json* Find(const nlohmann::json& j, const std::vector<std::string>& keys,
                           std::string* where) {
  const nlohmann::json* at = &j;
  *where = "";
  for (const std::string& k : keys) {
    *where += (where->empty() ? "" : ".") + k;
    if (!at->is_object() || !at->contains(k)) return nullptr;
    at = &(*at)[k];
  }
  return at;
}

absl::Status Missing(const std::string& path, const std::string& field, const char* expected) {
  return absl::InvalidArgumentError(
      absl::StrCat(path, ": field '", field, "' is missing or not ", expected));
}

std::string Num(std::optional<double> v, bool sign = false) {
  return v ? Fixed3(*v, sign) : "-";
}

// The figures a table row shows, as numbers, so rows can be averaged and differenced.
struct Row {
  std::string label;
  std::array<double, 3> r1{};
  std::optional<double> p95, p99, auc;
  std::string other;  // "rpt a/b, rev c/d" or "-"
};

Row FromSummary(const MetricsSummary& s) {
  // The evaluation folder names the run; the query foray's parent names the world.
  const std::string folder = std::filesystem::path(s.path).parent_path().filename().string();
  std::string label = folder.empty() ? s.name : folder;
  if (!folder.empty() && folder != s.name) label += " (" + s.name + ")";
  label += " — " + std::filesystem::path(s.query).parent_path().filename().string();
  Row r{label, s.recall_at_1, s.recall_at_p95, s.recall_at_p99, s.auc, "-"};
  if (s.misses && s.answered_by_other_category) {
    r.other = absl::StrCat((*s.answered_by_other_category)[1], " / ", (*s.misses)[1], ", ",
                           (*s.answered_by_other_category)[2], " / ", (*s.misses)[2]);
  }
  return r;
}

std::optional<double> MeanOf(const std::vector<std::optional<double>>& v) {
  double sum = 0;
  for (const auto& x : v) {
    if (!x) return std::nullopt;
    sum += *x;
  }
  return v.empty() ? std::nullopt : std::optional<double>(sum / v.size());
}

Row Mean(const std::string& label, const std::vector<Row>& rows) {
  Row m{label, {}, {}, {}, {}, "-"};
  std::vector<std::optional<double>> p95, p99, auc;
  for (const Row& r : rows) {
    for (int c = 0; c < 3; ++c) m.r1[c] += r.r1[c] / rows.size();
    p95.push_back(r.p95), p99.push_back(r.p99), auc.push_back(r.auc);
  }
  m.p95 = MeanOf(p95), m.p99 = MeanOf(p99), m.auc = MeanOf(auc);
  return m;
}

void Print(std::ostringstream& t, const Row& r, bool difference = false) {
  t << "| " << r.label;
  for (double v : r.r1) t << " | " << Percent2(v, difference);
  t << " | " << Num(r.p95, difference) << " | " << Num(r.p99, difference) << " | "
    << Num(r.auc, difference) << " | " << r.other << " |\n";
}

// "+b / −c, p" of one category's test, and where any of b or c are misses answered by
// the other category, how many ("other category b' / c'").
std::string McNemarCell(const McNemar& m) {
  const std::string p = m.p_value < 0.001 ? "< 0.001" : absl::StrFormat("%.3f", m.p_value);
  std::string cell = absl::StrCat("+", m.run_only, " / −", m.baseline_only, ", p ", p);
  if (m.run_only_other_category + m.baseline_only_other_category > 0) {
    absl::StrAppend(&cell, "; other category ", m.run_only_other_category, " / ",
                    m.baseline_only_other_category);
  }
  return cell;
}

// Checks that `runs` and `baselines` pair, as CompareTable needs them to.
absl::Status CheckPairs(const std::vector<MetricsSummary>& runs,
                        const std::vector<MetricsSummary>& baselines) {
  if (!baselines.empty() && baselines.size() != runs.size()) {
    return absl::InvalidArgumentError(absl::StrCat(runs.size(), " runs but ",
                                                   baselines.size(),
                                                   " baselines; they pair in order"));
  }
  for (size_t k = 0; k < baselines.size(); ++k) {
    const MetricsSummary &r = runs[k], &b = baselines[k];
    if (r.map != b.map || r.query != b.query || r.boundary_m != b.boundary_m) {
      return absl::InvalidArgumentError(absl::StrCat(
          "pair ", k + 1, " is not on the same forays and boundary: ", r.path,
          " (map ", r.map, ", query ", r.query, ", ", r.boundary_m, " m) against ", b.path,
          " (map ", b.map, ", query ", b.query, ", ", b.boundary_m, " m)"));
    }
  }
  return absl::OkStatus();
}

// The folder of a metrics.json ("." for a bare file name).
std::string FolderOf(const std::string& metrics_path) {
  const std::string dir = std::filesystem::path(metrics_path).parent_path().string();
  return dir.empty() ? std::string(".") : dir;
}

// A folder's own name, also for "." and paths ending in "/".
std::string FolderLabel(const std::string& dir) {
  std::error_code ec;
  const auto canonical = std::filesystem::weakly_canonical(dir, ec);
  return (ec ? std::filesystem::path(dir) : canonical).filename().string();
}

}  // namespace

absl::StatusOr<MetricsSummary> ReadMetricsSummary(const std::string& path) {
  MetricsSummary s;
  s.path = std::filesystem::is_directory(path) ? path + "/metrics.json" : path;
  std::ifstream f(s.path);
  if (!f) return absl::NotFoundError(absl::StrCat(s.path, ": cannot open"));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::parse_error& e) {
    return absl::InvalidArgumentError(absl::StrCat(s.path, ": not JSON: ", e.what()));
  }
  if (!j.is_object()) return absl::InvalidArgumentError(absl::StrCat(s.path, ": not a JSON object"));
  std::string where;
  for (auto [key, out] : {std::pair{"name", &s.name}, std::pair{"method", &s.method},
                          std::pair{"map", &s.map}, std::pair{"query", &s.query}}) {
    const nlohmann::json* v = Find(j, {key}, &where);
    if (v == nullptr || !v->is_string()) return Missing(s.path, where, "a string");
    *out = v->get<std::string>();
  }
  const nlohmann::json* b = Find(j, {"recall_at_n_boundary_m"}, &where);
  if (b == nullptr || !b->is_number()) return Missing(s.path, where, "a number");
  s.boundary_m = b->get<double>();
  const std::string bk = NumberKey(s.boundary_m);
  for (int c = 0; c < 3; ++c) {
    const nlohmann::json* r = Find(j, {"recall_at_n", CategoryKey(c)}, &where);
    if (r == nullptr || !r->is_array() || r->empty() || !(*r)[0].is_number()) {
      return Missing(s.path, where, "a non-empty list of numbers");
    }
    s.recall_at_1[c] = (*r)[0].get<double>();
    const nlohmann::json* q = Find(j, {"recall_at_n_queries", CategoryKey(c)}, &where);
    if (q == nullptr || !q->is_number_integer()) return Missing(s.path, where, "an integer");
    s.queries[c] = q->get<int64_t>();
  }
  // Optional figures: present when the evaluation computed them.
  for (auto [p, out] : {std::pair{"95", &s.recall_at_p95}, std::pair{"99", &s.recall_at_p99}}) {
    const nlohmann::json* v = Find(j, {"recall_at_p", "all", bk, p}, &where);
    if (v != nullptr && v->is_number()) *out = v->get<double>();
  }
  if (const nlohmann::json* v = Find(j, {"auc", "all", bk}, &where); v && v->is_number()) {
    s.auc = v->get<double>();
  }
  if (Find(j, {"recall_at_1_misses"}, &where) != nullptr) {
    std::array<int64_t, 3> misses{}, other{};
    for (int c = 0; c < 3; ++c) {
      for (auto [key, out] : {std::pair{"misses", &misses[c]},
                              std::pair{"answered_by_other_category", &other[c]}}) {
        const nlohmann::json* v = Find(j, {"recall_at_1_misses", CategoryKey(c), key}, &where);
        if (v == nullptr || !v->is_number_integer()) return Missing(s.path, where, "an integer");
        *out = v->get<int64_t>();
      }
    }
    s.misses = misses;
    s.answered_by_other_category = other;
  }
  return s;
}

absl::StatusOr<std::string> CompareTable(const std::vector<MetricsSummary>& runs,
                                         const std::vector<MetricsSummary>& baselines) {
  if (runs.empty()) return absl::InvalidArgumentError("no runs");
  for (const MetricsSummary& s : runs) {
    if (s.boundary_m != runs[0].boundary_m) {
      return absl::InvalidArgumentError(absl::StrCat(
          s.path, " scores Recall@N at ", s.boundary_m, " m, ", runs[0].path,
          " at ", runs[0].boundary_m, " m"));
    }
  }
  if (auto s = CheckPairs(runs, baselines); !s.ok()) return s;
  std::ostringstream t;
  const std::string bk = NumberKey(runs[0].boundary_m);
  t << "| run — world | R@1 all | rpt | rev | R@P95 | R@P99 | PR AUC | rpt / rev misses answered "
       "by the other category |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  std::vector<Row> run_rows, base_rows;
  for (const MetricsSummary& s : runs) run_rows.push_back(FromSummary(s));
  for (const MetricsSummary& s : baselines) base_rows.push_back(FromSummary(s));
  for (const Row& r : run_rows) Print(t, r);
  if (run_rows.size() > 1) Print(t, Mean("**mean of the runs**", run_rows));
  if (!base_rows.empty()) {
    for (Row r : base_rows) {
      r.label = "baseline: " + r.label;
      Print(t, r);
    }
    if (base_rows.size() > 1) Print(t, Mean("**mean of the baselines**", base_rows));
    std::vector<Row> diffs;
    for (size_t k = 0; k < run_rows.size(); ++k) {
      Row d{"", {}, {}, {}, {}, "-"};
      for (int c = 0; c < 3; ++c) d.r1[c] = run_rows[k].r1[c] - base_rows[k].r1[c];
      auto minus = [](std::optional<double> a, std::optional<double> b) {
        return a && b ? std::optional<double>(*a - *b) : std::nullopt;
      };
      d.p95 = minus(run_rows[k].p95, base_rows[k].p95);
      d.p99 = minus(run_rows[k].p99, base_rows[k].p99);
      d.auc = minus(run_rows[k].auc, base_rows[k].auc);
      diffs.push_back(d);
    }
    Print(t, Mean("**run − baseline, mean**", diffs), /*difference=*/true);
  }
  t << "\nRecall@1 at " << bk << " m in %, its differences in percentage points; Recall@P "
       "and PR AUC over all pairs at "
    << bk << " m, as fractions.\n";
  return t.str();
}

absl::StatusOr<std::string> PairedRecallTable(const std::vector<MetricsSummary>& runs,
                                              const std::vector<MetricsSummary>& baselines) {
  if (baselines.empty()) return absl::InvalidArgumentError("no baselines to pair with");
  if (auto s = CheckPairs(runs, baselines); !s.ok()) return s;
  std::ostringstream t;
  t << "| run against baseline — world | all | rpt | rev |\n|---|---|---|---|\n";
  std::array<McNemar, 3> pooled{};
  for (size_t k = 0; k < runs.size(); ++k) {
    const std::string run_dir = FolderOf(runs[k].path), base_dir = FolderOf(baselines[k].path);
    auto run = ReadQueryOutcomes(run_dir);
    if (!run.ok()) return run.status();
    auto base = ReadQueryOutcomes(base_dir);
    if (!base.ok()) return base.status();
    auto tests = PairOutcomes(*run, *base);
    if (!tests.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("pair ", k + 1, " (", run_dir,
                                                     " against ", base_dir, "): ",
                                                     tests.status().message()));
    }
    t << "| " << FolderLabel(run_dir) << " against " << FolderLabel(base_dir) << " — "
      << std::filesystem::path(runs[k].query).parent_path().filename().string();
    for (int c = 0; c < 3; ++c) {
      t << " | " << McNemarCell((*tests)[c]);
      pooled[c] = Pool(pooled[c], (*tests)[c]);
    }
    t << " |\n";
  }
  if (runs.size() > 1) {
    t << "| **pooled over the pairs**";
    for (const McNemar& m : pooled) t << " | " << McNemarCell(m);
    t << " |\n";
  }
  t << "\nPaired Recall@1 outcomes: +b queries the run answers right and the baseline wrong, "
       "−c the reverse; p is the exact two-sided McNemar test of b against c (queries of "
       "different worlds pool, being independent). \"Other category b' / c'\": of those, the "
       "misses (the baseline's among b, the run's among c) answered with a true place of the "
       "category the split masks, a pass driven the other way, where a vehicle is localised.\n";
  return t.str();
}

}  // namespace radarplace::eval
