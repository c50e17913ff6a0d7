#include "lib/train/training_log.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace radarplace::train {

std::string CsvHeader() {
  return "epoch,step,loss,images_per_s,val_recall1_all,val_recall1_rpt,val_recall1_rev\n";
}
std::string CsvRow(const StepRow& r) {
  std::string row = absl::StrFormat("%d,%d,%.6f,%.2f", r.epoch, r.step, r.loss, r.images_per_s);
  if (r.validated) {
    const ValidationScore& v = r.validation;
    // A category the pair has no query of has no recall: its field stays empty.
    auto field = [&](double recall, int64_t queries) {
      return NoQueriesIn(v, queries) ? std::string() : absl::StrFormat("%.6f", recall);
    };
    absl::StrAppend(&row, absl::StrFormat(",%.6f,", v.recall1_all), field(v.recall1_rpt, v.queries_rpt),
                    ",", field(v.recall1_rev, v.queries_rev), "\n");
  } else {
    row += ",,,\n";
  }
  return row;
}

nlohmann::json RowJson(const StepRow& r) {
  nlohmann::json row = {r.epoch, r.step, r.loss, r.images_per_s};
  if (r.validated) {
    const ValidationScore& v = r.validation;
    for (double x : {v.recall1_all, v.recall1_rpt, v.recall1_rev}) row.push_back(x);
    for (int64_t n : {v.queries_all, v.queries_rpt, v.queries_rev}) row.push_back(n);
  }
  return row;
}

StepRow RowFromJson(const nlohmann::json& r) {
  StepRow row;
  row.epoch = r.at(0).get<int>();
  row.step = r.at(1).get<int64_t>();
  row.loss = r.at(2).get<double>();
  row.images_per_s = r.at(3).get<double>();
  if (r.size() >= 7) {
    row.validated = true;
    row.validation.recall1_all = r.at(4).get<double>();
    row.validation.recall1_rpt = r.at(5).get<double>();
    row.validation.recall1_rev = r.at(6).get<double>();
    if (r.size() >= 10) {  // rows written before the counts have none
      row.validation.queries_all = r.at(7).get<int64_t>();
      row.validation.queries_rpt = r.at(8).get<int64_t>();
      row.validation.queries_rev = r.at(9).get<int64_t>();
    }
  }
  return row;
}

nlohmann::json ScoreJson(const ValidationScore& s) {
  nlohmann::json j = {{"recall1_all", s.recall1_all}, {"recall1_rpt", s.recall1_rpt},
                      {"recall1_rev", s.recall1_rev}};
  if (s.queries_all > 0) {
    j["queries"] = {{"all", s.queries_all}, {"rpt", s.queries_rpt}, {"rev", s.queries_rev}};
  }
  return j;
}

ValidationScore ScoreFromJson(const nlohmann::json& j) {
  ValidationScore s;
  s.recall1_all = j.at("recall1_all").get<double>();
  s.recall1_rpt = j.at("recall1_rpt").get<double>();
  s.recall1_rev = j.at("recall1_rev").get<double>();
  if (j.contains("queries")) {
    s.queries_all = j["queries"].at("all").get<int64_t>();
    s.queries_rpt = j["queries"].at("rpt").get<int64_t>();
    s.queries_rev = j["queries"].at("rev").get<int64_t>();
  }
  return s;
}

const StepRow* BestRow(const std::vector<StepRow>& rows) {
  const StepRow* best = nullptr;
  for (const auto& r : rows) {
    if (r.validated && (best == nullptr || r.validation.recall1_all > best->validation.recall1_all)) {
      best = &r;
    }
  }
  return best;
}

}  // namespace radarplace::train
