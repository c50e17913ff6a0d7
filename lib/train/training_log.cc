#include "lib/train/training_log.h"

#include "absl/strings/str_format.h"

namespace radarplace::train {

std::string CsvHeader() {
  return "epoch,step,loss,images_per_s,val_recall1_all,val_recall1_rpt,val_recall1_rev\n";
}
std::string CsvRow(const StepRow& r) {
  std::string row = absl::StrFormat("%d,%d,%.6f,%.2f", r.epoch, r.step, r.loss, r.images_per_s);
  if (r.validated) {
    absl::StrAppendFormat(&row, ",%.6f,%.6f,%.6f\n", r.validation.recall1_all,
                          r.validation.recall1_rpt, r.validation.recall1_rev);
  } else {
    row += ",,,\n";
  }
  return row;
}

nlohmann::json RowJson(const StepRow& r) {
  nlohmann::json row = {r.epoch, r.step, r.loss, r.images_per_s};
  if (r.validated) {
    for (double v : {r.validation.recall1_all, r.validation.recall1_rpt, r.validation.recall1_rev}) {
      row.push_back(v);
    }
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
    row.validation = {r.at(4).get<double>(), r.at(5).get<double>(), r.at(6).get<double>()};
  }
  return row;
}

nlohmann::json ScoreJson(const ValidationScore& s) {
  return {{"recall1_all", s.recall1_all}, {"recall1_rpt", s.recall1_rpt}, {"recall1_rev", s.recall1_rev}};
}

ValidationScore ScoreFromJson(const nlohmann::json& j) {
  return {j.at("recall1_all").get<double>(), j.at("recall1_rpt").get<double>(),
          j.at("recall1_rev").get<double>()};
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
