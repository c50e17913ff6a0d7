#include "client/recall_summary.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace radarplace::client {

bool SameHeading(const radar::Pose2D& a, const radar::Pose2D& b) {
  return std::abs(radar::WrapAngle(a.yaw - b.yaw)) < M_PI / 2;
}

RecallSummary SummarizeRecall(const std::vector<QueryOutcome>& outcomes,
                              const std::vector<radar::Pose2D>& map, double radius_m) {
  RecallSummary s;
  s.exact_denominators = !map.empty();
  for (const auto& o : outcomes) {
    ++s.queries;
    const bool correct = o.best && radar::PlanarDistance(o.query, *o.best) <= radius_m;
    const bool best_rpt = o.best && SameHeading(o.query, *o.best);
    if (o.accepted) {
      ++s.accepted;
      if (correct) ++s.accepted_correct;
    }
    bool near_any = false, near_rpt = false, near_rev = false;
    if (s.exact_denominators) {
      for (const auto& m : map) {
        if (radar::PlanarDistance(o.query, m) > radius_m) continue;
        near_any = true;
        if (SameHeading(o.query, m)) near_rpt = true;
      }
      near_rev = near_any && !near_rpt;
    } else {
      near_any = true;
      near_rpt = !o.best || best_rpt;
      near_rev = o.best && !best_rpt;
    }
    if (near_any) {
      ++s.all.eligible;
      if (correct) ++s.all.correct;
    }
    // Without the map, the category is the match's heading; with it, the query's own.
    if (near_rpt) {
      ++s.rpt.eligible;
      if (correct && (s.exact_denominators || best_rpt)) ++s.rpt.correct;
    }
    if (near_rev) {
      ++s.rev.eligible;
      if (correct && (s.exact_denominators || !best_rpt)) ++s.rev.correct;
    }
  }
  return s;
}

std::string FormatRecall(const RecallSummary& s, bool with_acceptance) {
  auto part = [](const char* name, const RecallCounts& c) {
    if (c.eligible == 0) return absl::StrFormat("%s  n/a (0 queries)", name);
    return absl::StrFormat("%s %.3f (%d/%d)", name, c.recall(), c.correct, c.eligible);
  };
  const std::string acceptance =
      with_acceptance ? absl::StrFormat("   accepted %.1f %% (%d of %d; %d of them correct)",
                                        100.0 * s.acceptance_rate(), s.accepted, s.queries,
                                        s.accepted_correct)
                      : "";
  return absl::StrFormat(
      "Recall@1 (%.0f m): %s   %s   %s%s%s", kRecallRadiusM, part("all", s.all),
      part("rpt", s.rpt), part("rev", s.rev), acceptance,
      s.exact_denominators ? "" : "  [rpt/rev split by the match's heading: pass --map-foray for exact]");
}

}  // namespace radarplace::client
