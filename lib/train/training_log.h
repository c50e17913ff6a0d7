// INTERNAL to the trainer: one row of a training run's log (train_log.csv and the
// checkpoint's state.json), with its held-out score where the step was validated.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lib/train/validation.h"

namespace radarplace::train {

struct StepRow {
  int epoch = 0;
  int64_t step = 0;
  double loss = 0;
  double images_per_s = 0;
  bool validated = false;          // the fields below hold a held-out score
  ValidationScore validation;
};

// train_log.csv: the header line and one line per step (empty val_* fields when the
// step was not validated).
std::string CsvHeader();
std::string CsvRow(const StepRow& r);

// state.json rows: [epoch, step, loss, images/s] plus [all, rpt, rev] and their query
// counts when validated (rows written before the counts have the recalls only).
// RowFromJson throws nlohmann::json::exception on a malformed row.
nlohmann::json RowJson(const StepRow& r);
StepRow RowFromJson(const nlohmann::json& r);

// A held-out score as {"recall1_all", "recall1_rpt", "recall1_rev", "queries": {"all",
// "rpt", "rev"}} (model.json's training.validation entries and the checkpoint's initial
// score), and back; ScoreFromJson throws nlohmann::json::exception when a recall is
// missing (the counts are optional: records older than them have none).
nlohmann::json ScoreJson(const ValidationScore& s);
ValidationScore ScoreFromJson(const nlohmann::json& j);

// The best validated row so far (the earliest among equals), or null.
const StepRow* BestRow(const std::vector<StepRow>& rows);

}  // namespace radarplace::train
