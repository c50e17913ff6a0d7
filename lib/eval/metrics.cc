#include "lib/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace radarplace::eval {

const char* CategoryName(Category c) {
  switch (c) {
    case Category::kAll: return "all";
    case Category::kRpt: return "rpt";
    case Category::kRev: return "rev";
  }
  return "unknown";
}

namespace {
// Local so the metrics need only lib/radar's Pose2D type, not its library.
double Planar(const radar::Pose2D& a, const radar::Pose2D& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}
// |a − b| wrapped to [0, π].
double AbsHeadingDifference(double a, double b) {
  double d = std::fmod(std::abs(a - b), 2 * M_PI);
  return d > M_PI ? 2 * M_PI - d : d;
}
}  // namespace

PairLabel LabelPair(const radar::Pose2D& q, const radar::Pose2D& m, Category category,
                    double boundary_m, double rpt_max_heading_deg) {
  const bool near = Planar(q, m) <= boundary_m;
  if (!near) return PairLabel::kFalse;
  if (category == Category::kAll) return PairLabel::kTrue;
  const double dyaw_deg = AbsHeadingDifference(q.yaw, m.yaw) * 180.0 / M_PI;
  const bool is_rpt = dyaw_deg < rpt_max_heading_deg;
  const bool wanted = (category == Category::kRpt) == is_rpt;
  return wanted ? PairLabel::kTrue : PairLabel::kMasked;
}

namespace {
double FBeta(double p, double r, double beta) {
  const double b2 = beta * beta;
  const double den = b2 * p + r;
  return den > 0 ? (1 + b2) * p * r / den : 0.0;
}
}  // namespace

PrSummary SummarisePr(std::vector<std::pair<float, bool>> samples, int64_t num_positives,
                      const std::vector<double>& precisions) {
  PrSummary s;
  s.num_positives = num_positives;
  s.num_samples = static_cast<int64_t>(samples.size());
  s.recall_at_p.assign(precisions.size(), 0.0);
  s.threshold_at_p.assign(precisions.size(), std::numeric_limits<float>::infinity());
  // Non-finite distances are never predicted positive: drop them from the sweep.
  samples.erase(std::remove_if(samples.begin(), samples.end(),
                               [](const auto& x) { return !std::isfinite(x.first); }),
                samples.end());
  std::sort(samples.begin(), samples.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  int64_t tp = 0, fp = 0;
  for (size_t i = 0; i < samples.size();) {
    const float t = samples[i].first;
    for (; i < samples.size() && samples[i].first == t; ++i) (samples[i].second ? tp : fp)++;
    PrPoint pt;
    pt.threshold = t;
    pt.precision = double(tp) / double(tp + fp);
    pt.recall = num_positives > 0 ? double(tp) / double(num_positives) : 0.0;
    s.curve.push_back(pt);
  }
  double prev_r = 0, prev_p = 1;  // sklearn's appended (R=0, P=1) end point
  for (const PrPoint& pt : s.curve) {
    s.auc += (pt.recall - prev_r) * (pt.precision + prev_p) / 2;
    s.average_precision += (pt.recall - prev_r) * pt.precision;
    prev_r = pt.recall;
    prev_p = pt.precision;
    s.f0_5 = std::max(s.f0_5, FBeta(pt.precision, pt.recall, 0.5));
    s.f1 = std::max(s.f1, FBeta(pt.precision, pt.recall, 1.0));
    s.f2 = std::max(s.f2, FBeta(pt.precision, pt.recall, 2.0));
    for (size_t k = 0; k < precisions.size(); ++k) {
      // A tiny tolerance so that e.g. 4/5 counts as precision 0.80.
      if (pt.precision + 1e-12 >= precisions[k] && pt.recall > s.recall_at_p[k]) {
        s.recall_at_p[k] = pt.recall;
        s.threshold_at_p[k] = pt.threshold;
      }
    }
  }
  return s;
}

PrSummary PrecisionRecall(const MatrixInput& input, Category category, double boundary_m,
                          const EvalOptions& options) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  std::vector<std::pair<float, bool>> samples;
  samples.reserve(static_cast<size_t>(nq * nm));
  int64_t positives = 0;
  for (int64_t i = 0; i < nq; ++i) {
    const radar::Pose2D& q = (*input.query_poses)[i];
    const float* row = input.distances + i * nm;
    for (int64_t j = 0; j < nm; ++j) {
      const PairLabel l =
          LabelPair(q, (*input.map_poses)[j], category, boundary_m, options.rpt_max_heading_deg);
      if (l == PairLabel::kMasked) continue;
      const bool t = l == PairLabel::kTrue;
      positives += t;
      samples.emplace_back(row[j], t);
    }
  }
  PrSummary s = SummarisePr(std::move(samples), positives, options.precisions);
  s.boundary_m = boundary_m;
  s.category = category;
  return s;
}

RecallAtNResult RecallAtN(const MatrixInput& input, Category category,
                          const EvalOptions& options) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  const int max_n = std::max(1, options.max_n);
  RecallAtNResult result;
  result.category = category;
  result.boundary_m = options.recall_at_n_boundary_m;
  std::vector<int64_t> hits_at(max_n + 1, 0);  // queries whose first true hit is at rank r
  std::vector<int64_t> cand;
  std::vector<uint8_t> truth(nm);
  for (int64_t i = 0; i < nq; ++i) {
    const radar::Pose2D& q = (*input.query_poses)[i];
    const float* row = input.distances + i * nm;
    cand.clear();
    bool any_true = false;
    for (int64_t j = 0; j < nm; ++j) {
      const PairLabel l = LabelPair(q, (*input.map_poses)[j], category,
                                    options.recall_at_n_boundary_m, options.rpt_max_heading_deg);
      if (l == PairLabel::kMasked) continue;
      truth[j] = l == PairLabel::kTrue;
      any_true |= truth[j] != 0;
      if (std::isfinite(row[j])) cand.push_back(j);
    }
    if (!any_true) continue;
    ++result.num_queries;
    const size_t k = std::min<size_t>(max_n, cand.size());
    auto closer = [row](int64_t a, int64_t b) { return row[a] != row[b] ? row[a] < row[b] : a < b; };
    std::partial_sort(cand.begin(), cand.begin() + k, cand.end(), closer);
    for (size_t r = 0; r < k; ++r) {
      if (truth[cand[r]]) {
        ++hits_at[r + 1];
        break;
      }
    }
  }
  result.recall.assign(max_n, 0.0);
  int64_t cumulative = 0;
  for (int n = 1; n <= max_n; ++n) {
    cumulative += hits_at[n];
    result.recall[n - 1] = result.num_queries > 0 ? double(cumulative) / result.num_queries : 0.0;
  }
  return result;
}

const PrSummary* Evaluation::Pr(Category c, double boundary_m) const {
  for (const auto& s : pr) {
    if (s.category == c && s.boundary_m == boundary_m) return &s;
  }
  return nullptr;
}

const RecallAtNResult* Evaluation::RecallN(Category c) const {
  for (const auto& r : recall_at_n) {
    if (r.category == c) return &r;
  }
  return nullptr;
}

Evaluation Evaluate(const MatrixInput& input, const EvalOptions& options) {
  Evaluation e;
  e.options = options;
  for (Category c : kAllCategories) {
    e.recall_at_n.push_back(RecallAtN(input, c, options));
    for (double b : options.boundaries_m) e.pr.push_back(PrecisionRecall(input, c, b, options));
  }
  return e;
}

std::vector<std::vector<int64_t>> TopMatches(const MatrixInput& input, int k) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  std::vector<std::vector<int64_t>> out(nq);
  std::vector<int64_t> cand;
  for (int64_t i = 0; i < nq; ++i) {
    const float* row = input.distances + i * nm;
    cand.clear();
    for (int64_t j = 0; j < nm; ++j) {
      if (std::isfinite(row[j])) cand.push_back(j);
    }
    const size_t kk = std::min<size_t>(std::max(0, k), cand.size());
    std::partial_sort(cand.begin(), cand.begin() + kk, cand.end(), [row](int64_t a, int64_t b) {
      return row[a] != row[b] ? row[a] < row[b] : a < b;
    });
    out[i].assign(cand.begin(), cand.begin() + kk);
  }
  return out;
}

}  // namespace radarplace::eval
