// What a training run is before its first step: the options checked, the network
// resolved, the forays opened, the batch sampler and validation pairs built, and what
// model.json records of them. Internal to lib/train (trainer.cc); torch-free, so option
// checks (ValidateTrainOptions) cost no libtorch compile here.
//
// Thread-compatible.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "lib/model/model_manifest.h"
#include "lib/model/network_config.h"
#include "lib/radar/foray.h"
#include "lib/train/batch_sampler.h"
#include "lib/train/trainer.h"
#include "lib/train/validation.h"

namespace radarplace::train {

struct TrainingSetup {
  model::NetworkConfig config;
  Strategy strategy = Strategy::kVTR2;
  std::vector<radar::Foray> forays;
  std::unique_ptr<BatchSampler> sampler;
  std::unique_ptr<Validator> validator;  // null without a validation pair
  int steps_per_epoch = 0;
  size_t total_scans = 0;
  size_t cropped_scan_bytes = 0;  // one scan in the cache (the first scan's shape)
  double cross_drive_radius_m = 0;  // as run: 0 when optional and a foray has no poses
  std::string cross_drive_note;     // why cross-drive positives were turned off, if they were
  std::optional<model::ModelManifest> init;  // the model whose weights the run starts from
};

// Checks every option but the device (trainer.cc checks it with libtorch), opens the
// forays (decoding one scan, so an unreadable foray fails before training) and the
// validation pairs, and builds the sampler. Errors name the option or foray.
absl::StatusOr<TrainingSetup> PrepareTrainingSetup(const TrainOptions& o);

// The scan cache's budget in bytes for this run (TrainOptions::cache_mb, -1 = automatic).
size_t ScanCacheBudget(const TrainOptions& o, const TrainingSetup& setup);

// The run's configuration as model.json's "training" section and the checkpoint record it.
nlohmann::json TrainingConfigJson(const TrainOptions& o, const TrainingSetup& s);

}  // namespace radarplace::train
