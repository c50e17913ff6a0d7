#include "lib/eval/paired_outcomes.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "lib/eval/metrics.h"

namespace radarplace::eval {
namespace {

int CategoryIndex(const std::string& name) {
  for (int c = 0; c < 3; ++c) {
    if (name == CategoryName(kAllCategories[c])) return c;
  }
  return -1;
}

}  // namespace

absl::StatusOr<QueryHits> ReadQueryOutcomes(const std::string& path) {
  // A folder, or a name that is not a .csv file, is an evaluation folder.
  const bool is_csv = path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  const std::string file =
      std::filesystem::is_directory(path) || !is_csv ? path + "/misses.csv" : path;
  std::ifstream in(file);
  if (!in) return absl::NotFoundError(absl::StrCat(file, ": cannot open"));
  std::string line;
  if (!std::getline(in, line) || line.rfind("category,query_timestamp,outcome", 0) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        file, ": line 1: expected the header 'category,query_timestamp,outcome,...', got '",
        line, "'"));
  }
  QueryHits hits;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string> fields = absl::StrSplit(line, ',');
    auto bad = [&](const std::string& what) {
      return absl::InvalidArgumentError(absl::StrCat(file, ": line ", number, ": ", what));
    };
    if (fields.size() < 3) {
      return bad(absl::StrCat("expected at least 3 fields, got ", fields.size()));
    }
    const int c = CategoryIndex(fields[0]);
    if (c < 0) {
      return bad(absl::StrCat("category: expected all, rpt or rev, got '", fields[0], "'"));
    }
    int64_t timestamp = 0;
    const std::string& t = fields[1];
    auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), timestamp);
    if (ec != std::errc() || end != t.data() + t.size()) {
      return bad(absl::StrCat("query_timestamp: expected an integer, got '", t, "'"));
    }
    const std::string& o = fields[2];
    std::optional<RecallAtOneOutcome> outcome;
    for (RecallAtOneOutcome k :
         {RecallAtOneOutcome::kHit, RecallAtOneOutcome::kAnsweredByOtherCategory,
          RecallAtOneOutcome::kAnswerNear, RecallAtOneOutcome::kAnswerFar}) {
      if (o == OutcomeName(k)) outcome = k;
    }
    if (!outcome) {
      return bad(absl::StrCat("outcome: expected hit, other_category, near or far, got '", o, "'"));
    }
    if (!hits[c].emplace(timestamp, *outcome).second) {
      return bad(absl::StrCat("query ", timestamp, " appears twice in category ", fields[0]));
    }
  }
  return hits;
}

double McNemarExactP(int64_t b, int64_t c) {
  const int64_t n = b + c;
  if (n <= 0) return 1;
  const int64_t k = std::min(b, c);
  // P(X ≤ k) = Σ C(n, i) / 2^n. Each term is carried as its logarithm, log C(n, i) built
  // up as Σ log((n − j + 1) / j), because 2^−n underflows a double beyond n ≈ 1,074.
  const double log_half_n = n * std::log(0.5);
  double log_choose = 0, tail = std::exp(log_half_n);
  for (int64_t i = 1; i <= k; ++i) {
    log_choose += std::log(static_cast<double>(n - i + 1) / i);
    tail += std::exp(log_choose + log_half_n);
  }
  return std::min(1.0, 2 * tail);
}

absl::StatusOr<std::array<McNemar, 3>> PairOutcomes(const QueryHits& run,
                                                    const QueryHits& baseline) {
  std::array<McNemar, 3> out;
  for (int c = 0; c < 3; ++c) {
    const char* category = CategoryName(kAllCategories[c]);
    if (run[c].size() != baseline[c].size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "category ", category, ": the run counts ", run[c].size(), " queries, the baseline ",
          baseline[c].size(), "; a pair must score the same map and query at one boundary"));
    }
    McNemar& m = out[c];
    constexpr RecallAtOneOutcome kHit = RecallAtOneOutcome::kHit;
    constexpr RecallAtOneOutcome kOther = RecallAtOneOutcome::kAnsweredByOtherCategory;
    for (const auto& [timestamp, outcome] : run[c]) {
      auto it = baseline[c].find(timestamp);
      if (it == baseline[c].end()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "category ", category, ": query ", timestamp,
            " is counted by the run but not by the baseline"));
      }
      const RecallAtOneOutcome base = it->second;
      ++m.paired;
      if (outcome == kHit && base != kHit) {
        ++m.run_only;
        m.run_only_other_category += base == kOther;
      }
      if (outcome != kHit && base == kHit) {
        ++m.baseline_only;
        m.baseline_only_other_category += outcome == kOther;
      }
    }
    m.p_value = McNemarExactP(m.run_only, m.baseline_only);
  }
  return out;
}

McNemar Pool(const McNemar& a, const McNemar& b) {
  McNemar m;
  m.paired = a.paired + b.paired;
  m.run_only = a.run_only + b.run_only;
  m.baseline_only = a.baseline_only + b.baseline_only;
  m.run_only_other_category = a.run_only_other_category + b.run_only_other_category;
  m.baseline_only_other_category =
      a.baseline_only_other_category + b.baseline_only_other_category;
  m.p_value = McNemarExactP(m.run_only, m.baseline_only);
  return m;
}

}  // namespace radarplace::eval
