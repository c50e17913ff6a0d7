#include "lib/train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "absl/strings/str_format.h"
#include "lib/common/progress.h"
#include "lib/model/model_folder.h"
#include "lib/model/networks.h"
#include "lib/model/tensor_memory_pool.h"
#include "lib/radar/foray.h"
#include "lib/train/batch_loader.h"
#include "lib/train/batch_sampler.h"
#include "lib/train/checkpoint.h"
#include "lib/train/family_loss.h"
#include "lib/train/instance_loss.h"
#include "lib/train/look_alike_mining.h"
#include "lib/train/loss_curve.h"
#include "lib/train/training_log.h"
#include "lib/train/training_setup.h"
#include "lib/train/validation.h"
#include "lib/train/weight_average.h"

namespace radarplace::train {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

absl::Status CheckDevice(const std::string& device) {
  if (device == "cpu") return absl::OkStatus();
  if (device == "cuda") {
    if (!torch::cuda::is_available()) {
      return absl::FailedPreconditionError(
          "device: cuda requested but this libtorch build sees no CUDA device");
    }
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat("device: expected cpu or cuda, got '", device, "'"));
}

absl::Status WriteText(const std::string& path, const std::string& text) {
  return Env::Default()->WriteFileAtomically(path, text);
}

}  // namespace

absl::Status ValidateTrainOptions(const TrainOptions& options) {
  if (auto s = CheckDevice(options.device); !s.ok()) return s;
  return PrepareTrainingSetup(options).status();
}

absl::StatusOr<TrainResult> Train(const TrainOptions& o) {
  const auto wall_start = std::chrono::steady_clock::now();
  if (auto s = CheckDevice(o.device); !s.ok()) return s;
  auto setup_or = PrepareTrainingSetup(o);
  if (!setup_or.ok()) return setup_or.status();
  TrainingSetup& setup = *setup_or;
  // A change to what was asked for is said whether or not progress is shown.
  if (!setup.cross_drive_note.empty()) {
    std::fprintf(stderr, "train: %s\n", setup.cross_drive_note.c_str());
  }
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) return absl::InternalError(absl::StrCat(o.out_dir, ": cannot create: ", ec.message()));

  const int threads = o.threads > 0 ? o.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);
  // Every step allocates the same activation and gradient buffers; reusing them instead of
  // faulting fresh pages in from the kernel makes a CPU step 2-3x faster.
  model::EnsureTensorMemoryPool(model::kTrainingTensorPoolMiB);
  const torch::Device device(o.device == "cuda" ? torch::kCUDA : torch::kCPU);
  torch::manual_seed(o.seed);  // initial weights
  model::EmbeddingNet net(setup.config);
  if (setup.init) {
    if (auto s = model::LoadWeights(*net, o.init_from + "/" + setup.init->weights_file); !s.ok()) {
      return s;
    }
  }
  // Look-alikes come from the starting weights, before a checkpoint replaces them.
  if (o.look_alikes.enabled()) {
    auto lists = MineLookAlikes(*net, setup.forays, *setup.sampler, setup.config, o.look_alikes,
                                threads, o.show_progress);
    if (!lists.ok()) return lists.status();
    if (auto s = setup.sampler->SetLookAlikes(*std::move(lists), o.look_alikes.share); !s.ok()) {
      return s;
    }
  }
  net->to(device);
  net->train();
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate));
  std::optional<WeightAverage> average;
  if (o.weight_average_decay > 0) average.emplace(*net, o.weight_average_decay);

  const json config = TrainingConfigJson(o, setup);
  Checkpoint checkpoint(o.out_dir);
  int epochs_done = 0;
  std::vector<double> epoch_losses;
  std::vector<StepRow> rows;
  // The initial weights' score: the baseline every validation is read against
  // (recorded in model.json and drawn on the curve; a candidate for the kept weights
  // with initial_candidate). A fresh run measures it; a resumed one has it from the
  // checkpoint.
  std::optional<ValidationScore> initial_score;
  if (o.resume && checkpoint.exists()) {
    if (auto s = checkpoint.Load(*net, optimizer, config, &epochs_done, &epoch_losses, &rows,
                                 &initial_score, average ? &*average : nullptr);
        !s.ok()) {
      return s;
    }
  }
  const int64_t spe = setup.steps_per_epoch;
  const int64_t first_step = static_cast<int64_t>(epochs_done) * spe;
  const int64_t end_step = static_cast<int64_t>(o.epochs) * spe;

  const std::string csv_path = o.out_dir + "/train_log.csv";
  {
    std::string text = CsvHeader();
    for (const auto& r : rows) text += CsvRow(r);
    if (auto s = WriteText(csv_path, text); !s.ok()) return s;
  }
  std::ofstream csv(csv_path, std::ios::app);

  TrainResult result;
  result.model_dir = o.out_dir;
  const std::string best_weights = o.out_dir + "/best_weights.pt";
  // What model.json says of the model, for the validation folder and the result alike:
  // its strategy and the query search it is served (and validated) with.
  model::ModelManifest served;
  served.info.strategy = StrategyName(setup.strategy);
  served.info.query_headings = o.query_headings;
  served.info.query_lateral_m = o.query_lateral_m;
  // Scores the current weights on the held-out pair (through a model folder, exactly as
  // `radarplace eval` would read it).
  auto score_now = [&]() -> absl::StatusOr<ValidationScore> {
    const std::string dir = o.out_dir + "/validation";
    net->eval();
    net->to(torch::kCPU);
    auto saved = model::SaveModelFolder(dir, *net, served);
    absl::StatusOr<ValidationScore> score =
        saved.ok() ? setup.validator->Score(dir, threads) : saved.status();
    net->to(device);
    net->train();
    return score;
  };
  // Scores into `row`; keeps the weights in best_weights.pt when they beat every earlier
  // validation of this run. With weight averaging both are the average's.
  const bool initial_competes = o.initial_candidate && setup.validator != nullptr;
  auto validate = [&](StepRow* row) -> absl::Status {
    const StepRow* previous_best = BestRow(rows);
    double to_beat = previous_best ? previous_best->validation.recall1_all : -1;
    if (initial_competes && initial_score) to_beat = std::max(to_beat, initial_score->recall1_all);
    if (average) average->Swap(*net);
    auto score = score_now();
    absl::Status kept = absl::OkStatus();
    if (score.ok() && score->recall1_all > to_beat) {
      kept = model::SaveWeights(*net, best_weights);
    }
    if (average) average->Swap(*net);
    if (!score.ok()) return score.status();
    if (!kept.ok()) return kept;
    row->validated = true;
    row->validation = *score;
    ++result.validations;
    return absl::OkStatus();
  };
  // A run of 0 epochs is scored too: its model folder is the baseline itself.
  if (setup.validator && first_step == 0 && !initial_score) {
    auto score = score_now();
    if (!score.ok()) return score.status();
    initial_score = *score;
    // As a candidate, the starting weights are the first kept ones (the checkpoint
    // carries the file across a resume).
    if (initial_competes && first_step < end_step) {
      if (auto s = model::SaveWeights(*net, best_weights); !s.ok()) return s;
    }
    if (o.show_progress) {
      std::fprintf(stderr, "initial weights: held-out %s\n", DescribeScore(*score).c_str());
    }
  }
  result.initial = initial_score;
  std::string last_validation;
  const int images_per_step = 2 * o.batch;
  const int w = setup.config.width;
  double train_seconds = 0;
  int64_t steps_run = 0;
  if (first_step < end_step) {
    result.cache_budget_bytes = ScanCacheBudget(o, setup);
    BatchLoader loader(setup.forays, *setup.sampler, {w, setup.config.metres_per_pixel}, o.seed,
                       first_step, end_step, o.loader_threads, o.prefetch_batches,
                       result.cache_budget_bytes, o.augment);
    std::unique_ptr<Progress> progress;
    if (o.show_progress) {
      progress = std::make_unique<Progress>(absl::StrCat("train ", StrategyName(setup.strategy)),
                                            end_step - first_step, "steps");
    }
    double epoch_sum = 0;
    int epoch_count = 0;
    for (int64_t step = first_step; step < end_step; ++step) {
      auto batch = loader.Next();
      if (!batch.ok()) return batch.status();
      const auto t0 = std::chrono::steady_clock::now();
      torch::manual_seed(StepSeed(o.seed ^ 0x5eedull, step));  // dropout masks of this step
      auto x = torch::from_blob(batch->images.data(), {batch->count, 1, w, w}, torch::kFloat32)
                   .to(device);
      // fc6 once; the dropout samples and, with the family loss, the closed-form
      // families from it.
      const auto hidden = net->HeadPre(net->Trunk(x));
      auto loss = InstanceLoss(net->HeadPost(hidden, /*stochastic=*/true), o.temperature);
      if (o.family_loss_weight > 0) {
        loss = loss + o.family_loss_weight *
                          FamilyInstanceLoss(net->HeadPost(hidden, /*stochastic=*/false),
                                             net->ClosedFormVariance(hidden), o.temperature,
                                             o.family_loss_variances_only
                                                 ? FamilyLossTrains::kVariancesOnly
                                                 : FamilyLossTrains::kMeansAndVariances);
      }
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
      if (average) average->Update(*net);
      const double value = loss.item<double>();
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      train_seconds += dt;
      ++steps_run;
      if (!std::isfinite(value)) {
        return absl::InternalError(absl::StrCat("loss became ", value, " at step ", step));
      }
      const int epoch = static_cast<int>(step / spe);
      StepRow row;
      row.epoch = epoch;
      row.step = step;
      row.loss = value;
      row.images_per_s = images_per_step / std::max(dt, 1e-9);
      const int64_t every = o.validate_every > 0 ? o.validate_every : spe;
      if (setup.validator && ((step + 1) % every == 0 || step + 1 == end_step)) {
        if (auto s = validate(&row); !s.ok()) return s;
        last_validation = absl::StrFormat(" val R@1 %.3f", row.validation.recall1_all);
      }
      rows.push_back(row);
      csv << CsvRow(rows.back());
      csv.flush();
      epoch_sum += value;
      ++epoch_count;
      if (o.on_step) o.on_step(epoch, step, value);
      if (progress) {
        progress->Update(step - first_step + 1,
                         absl::StrFormat("epoch %d/%d loss %.4f %.1f img/s%s", epoch + 1, o.epochs,
                                         value, images_per_step * steps_run / train_seconds,
                                         last_validation));
      }
      if ((step + 1) % spe == 0) {  // end of an epoch: checkpoint
        epoch_losses.push_back(epoch_sum / epoch_count);
        if (result.first_loss == 0) result.first_loss = epoch_losses.back();
        epoch_sum = 0;
        epoch_count = 0;
        epochs_done = epoch + 1;
        if (auto s = checkpoint.Save(*net, optimizer, config, epochs_done, epoch_losses, rows,
                                    initial_score, average ? &*average : nullptr);
            !s.ok()) {
          return s;
        }
      }
    }
    const auto cache = loader.cache_stats();
    result.cache_hits = cache.hits;
    result.cache_misses = cache.misses;
    if (progress) {
      progress->Finish(absl::StrFormat(
          "loss %.4f, %.1f img/s, loader waited %.1fs, scan cache %.0f%% hits",
          rows.back().loss, images_per_step * steps_run / train_seconds, loader.wait_seconds(),
          100.0 * cache.HitRate()));
    }
  }

  // The model folder: weights (the best validated ones when validated), model.json, loss curve.
  net->eval();
  net->to(torch::kCPU);
  const StepRow* best = BestRow(rows);
  // Ties go to the earlier weights, as between steps.
  result.kept_initial = initial_competes && best != nullptr && initial_score &&
                        initial_score->recall1_all >= best->validation.recall1_all;
  if (result.kept_initial || best != nullptr) {
    // best_weights.pt holds the kept weights: the starting ones or the best step's.
    if (auto s = model::LoadWeights(*net, best_weights); !s.ok()) return s;
    const ValidationScore& kept = result.kept_initial ? *initial_score : best->validation;
    result.kept_score = kept;
    if (result.kept_initial) {
      best = nullptr;  // no step's weights are kept
    } else {
      result.best_step = best->step;
    }
  } else if (average) {
    average->Swap(*net);  // an unvalidated run keeps its last average
  }
  model::ModelManifest manifest = served;
  if (o.served_lateral_m) manifest.info.query_lateral_m = *o.served_lateral_m;
  json training = config;
  training["epochs"] = epochs_done;
  training["steps"] = static_cast<int64_t>(rows.size());
  training["epoch_losses"] = epoch_losses;
  training["device"] = o.device;
  if (best != nullptr || initial_score) {
    // A run of 0 epochs has no validated step, only its initial weights' score.
    json& validation = training["validation"];
    validation = best != nullptr          ? ScoreJson(best->validation)
                 : result.kept_initial ? ScoreJson(*initial_score)
                                       : json::object();
    if (result.kept_initial) validation["kept"] = "initial";
    // One pair is recorded as before (strings); several as lists.
    if (o.val_maps.size() == 1) {
      validation["map"] = o.val_maps.front();
      validation["query"] = o.val_queries.front();
    } else {
      validation["map"] = o.val_maps;
      validation["query"] = o.val_queries;
    }
    if (o.validation_maps_trained) validation["map_trained"] = true;
    if (best != nullptr) validation["best_step"] = best->step;
    if (initial_score) validation["initial"] = ScoreJson(*initial_score);
  }
  manifest.training_json = training.dump();
  auto saved = model::SaveModelFolder(o.out_dir, *net, manifest);
  if (!saved.ok()) return saved.status();
  std::vector<double> step_losses;
  std::vector<std::pair<int64_t, double>> validation_points;
  for (const auto& r : rows) {
    step_losses.push_back(r.loss);
    if (r.validated) validation_points.emplace_back(r.step, r.validation.recall1_all);
  }
  if (!step_losses.empty()) {
    const auto title = absl::StrFormat("%s  %s  W=%d  d=%d  batch %d  lr %g",
                                       StrategyName(setup.strategy), setup.config.backbone, w,
                                       setup.config.dim, o.batch, o.learning_rate);
    std::optional<double> initial_recall;
    if (initial_score) initial_recall = initial_score->recall1_all;
    if (auto s = DrawLossCurve(step_losses, static_cast<int>(spe), title,
                               o.out_dir + "/loss_curve.png", validation_points, initial_recall);
        !s.ok()) {
      return s;
    }
  }
  result.model_id = saved->info.model_id;
  result.epochs_done = epochs_done;
  result.steps_done = static_cast<int64_t>(rows.size());
  result.epoch_losses = epoch_losses;
  if (result.first_loss == 0 && !epoch_losses.empty()) result.first_loss = epoch_losses.front();
  result.final_loss = epoch_losses.empty() ? 0 : epoch_losses.back();
  result.scans_per_second = train_seconds > 0 ? images_per_step * steps_run / train_seconds : 0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace radarplace::train
