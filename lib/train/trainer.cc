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
#include "lib/common/lateral_pixels.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "lib/common/progress.h"
#include "lib/common/system_memory.h"
#include "lib/model/model_folder.h"
#include "lib/model/networks.h"
#include "lib/model/tensor_memory_pool.h"
#include "lib/radar/foray.h"
#include "lib/train/batch_loader.h"
#include "lib/train/batch_sampler.h"
#include "lib/train/checkpoint.h"
#include "lib/train/init_model.h"
#include "lib/train/instance_loss.h"
#include "lib/train/look_alike_mining.h"
#include "lib/train/loss_curve.h"
#include "lib/train/training_log.h"
#include "lib/train/validation.h"

namespace radarplace::train {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Setup {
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

// The scan cache's budget: the option, or with -1 room for every scan (plus the
// cache's per-entry bookkeeping) up to half the memory this process may use. Misses
// cost a PNG decode each, which takes a core from the network on a small machine: two
// benchmark cities (10,600 scans of 0.84 MB cropped for the lite geometry) need 8.9 GB,
// and a quarter of 24 GiB held two thirds of them (66 % hits over a 2,500-step run).
size_t ScanCacheBudget(const TrainOptions& o, const Setup& setup) {
  if (o.cache_mb >= 0) return static_cast<size_t>(o.cache_mb) << 20;
  constexpr size_t kEntryOverhead = 256;
  // Sized from the first scan: forays of one sensor share a shape. A larger sensor's
  // forays would fill it sooner (LRU then evicts; results do not change).
  const size_t everything = setup.total_scans * (setup.cropped_scan_bytes + kEntryOverhead);
  const size_t usable = UsableMemoryBytes();
  constexpr size_t kUnknownMachineBudget = size_t{1} << 30;  // memory size unreadable
  return std::min(everything, usable > 0 ? usable / 2 : kUnknownMachineBudget);
}

absl::StatusOr<model::NetworkConfig> ResolveConfig(const TrainOptions& o) {
  auto config = model::PresetConfig(o.preset);
  if (!config.ok()) return config.status();
  if (!o.backbone.empty()) config->backbone = o.backbone;
  if (!o.head.empty()) config->head = o.head;
  if (o.width > 0) config->width = o.width;
  if (o.metres_per_pixel > 0) config->metres_per_pixel = o.metres_per_pixel;
  if (o.dim > 0) config->dim = o.dim;
  if (o.dropout >= 0) config->dropout = o.dropout;
  if (auto s = config->Validate(); !s.ok()) return s;
  return config;
}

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

absl::StatusOr<Setup> PrepareSetup(const TrainOptions& o) {
  Setup setup;
  auto strategy = ParseStrategy(o.strategy);
  if (!strategy.ok()) return strategy.status();
  setup.strategy = *strategy;
  auto config = ResolveConfig(o);
  if (!config.ok()) return config.status();
  setup.config = *config;
  if (!o.init_from.empty()) {
    auto init = ReadInitModel(o.init_from, setup.config);
    if (!init.ok()) return init.status();
    setup.init = *std::move(init);
  }
  if (auto s = ValidateLookAlikeOptions(o.look_alikes); !s.ok()) return s;
  if (o.out_dir.empty()) return absl::InvalidArgumentError("out: an output folder is required");
  if (o.train_forays.empty()) return absl::InvalidArgumentError("train: at least one foray is required");
  if (o.epochs < 1) return absl::InvalidArgumentError(absl::StrCat("epochs: expected >= 1, got ", o.epochs));
  if (o.steps_per_epoch < 0) {
    return absl::InvalidArgumentError(absl::StrCat("steps: expected >= 0, got ", o.steps_per_epoch));
  }
  if (o.batch < 2) return absl::InvalidArgumentError(absl::StrCat("batch: expected >= 2, got ", o.batch));
  if (!model::ValidQueryHeadings(o.query_headings)) {
    return absl::InvalidArgumentError(
        absl::StrCat("query-headings: expected 1, 2 or 4, got ", o.query_headings));
  }
  if (!ValidLateralDistance(o.query_lateral_m, config->width, config->metres_per_pixel)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "query-lateral: ",
        LateralDistanceError(o.query_lateral_m, config->width, config->metres_per_pixel)));
  }
  if (!(o.learning_rate > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("lr: expected > 0, got ", o.learning_rate));
  }
  if (!(o.temperature > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("temperature: expected > 0, got ", o.temperature));
  }
  if (o.threads < 0 || o.loader_threads < 1 || o.prefetch_batches < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "threads >= 0, loader_threads >= 1 and prefetch_batches >= 1 expected, got ", o.threads,
        ", ", o.loader_threads, ", ", o.prefetch_batches));
  }
  if (o.cache_mb < -1) {
    return absl::InvalidArgumentError(
        absl::StrCat("cache_mb: expected -1 (automatic), 0 (off) or a size in MiB, got ", o.cache_mb));
  }
  if (auto s = CheckDevice(o.device); !s.ok()) return s;
  if (o.val_maps.size() != o.val_queries.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "validation: give both a map and a query foray for each pair, or neither; got ",
        o.val_maps.size(), " map and ", o.val_queries.size(), " query forays"));
  }
  if (o.validate_every < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("validate_every: expected >= 0 steps, got ", o.validate_every));
  }
  if (!o.val_maps.empty()) {
    auto validator = Validator::Open(o.val_maps, o.val_queries, o.train_forays);
    if (!validator.ok()) return validator.status();
    setup.validator = std::make_unique<Validator>(*std::move(validator));
  }
  std::vector<std::vector<int64_t>> timestamps;
  int num_azimuths = 0;
  for (const auto& dir : o.train_forays) {
    auto foray = radar::Foray::Open(dir);
    if (!foray.ok()) return foray.status();
    if (foray->size() == 0) return absl::InvalidArgumentError(absl::StrCat(dir, ": foray has no scans"));
    if (num_azimuths == 0) {
      // Decode one scan now: an unreadable foray fails before training starts.
      auto scan = foray->ReadScan(0);
      if (!scan.ok()) return scan.status();
      num_azimuths = scan->num_azimuths();
      const radar::CartesianGeometry geometry{setup.config.width, setup.config.metres_per_pixel};
      setup.cropped_scan_bytes = radar::CroppedScanCache::ScanBytes(
          radar::CropBins(*scan, geometry.BinsNeeded(scan->range_resolution_m)));
    }
    setup.total_scans += foray->size();
    timestamps.push_back(foray->timestamps_us());
    setup.forays.push_back(*std::move(foray));
  }
  if (auto s = o.augment.Validate(); !s.ok()) return s;
  if (!(o.offset_m >= 0)) {
    return absl::InvalidArgumentError(absl::StrCat("offset: expected >= 0 metres, got ", o.offset_m));
  }
  const int offset_px = static_cast<int>(std::lround(o.offset_m / setup.config.metres_per_pixel));
  if (!(o.cross_drive_radius_m >= 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cross-drive radius: expected >= 0 metres (0: off), got ", o.cross_drive_radius_m));
  }
  auto cross = CrossDriveFromForays(setup.forays, o.train_forays, o.cross_drive_radius_m,
                                    o.cross_drive_share, o.cross_drive_optional,
                                    &setup.cross_drive_note);
  if (!cross.ok()) return cross.status();
  setup.cross_drive_radius_m = cross->radius_m;  // the sampler keeps `cross` itself
  if (o.look_alikes.enabled() && !cross->enabled()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "look-alike negatives need the forays' ground-truth poses and cross-drive positives "
        "(--cross-drive-radius > 0)",
        setup.cross_drive_note.empty() ? "" : absl::StrCat("; ", setup.cross_drive_note)));
  }
  auto sampler = BatchSampler::Create(setup.strategy, {o.d_min_s, o.d_max_s}, std::move(timestamps),
                                      num_azimuths, o.batch, offset_px, o.one_foray_per_batch,
                                      *std::move(cross));
  if (!sampler.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        sampler.status().message(), " (forays: ", absl::StrJoin(o.train_forays, ", "), ")"));
  }
  setup.sampler = std::make_unique<BatchSampler>(*std::move(sampler));
  setup.steps_per_epoch = o.steps_per_epoch > 0
                              ? o.steps_per_epoch
                              : static_cast<int>((setup.total_scans + o.batch - 1) / o.batch);
  return setup;
}

json ConfigJson(const TrainOptions& o, const Setup& s) {
  json j = {{"backbone", s.config.backbone},   {"head", s.config.head},
          {"width", s.config.width},
          {"metres_per_pixel", s.config.metres_per_pixel}, {"dim", s.config.dim},
          {"dropout", s.config.dropout},     {"strategy", StrategyName(s.strategy)},
          {"batch", o.batch},                {"steps_per_epoch", s.steps_per_epoch},
          {"learning_rate", o.learning_rate}, {"temperature", o.temperature},
          {"d_min_s", o.d_min_s},            {"d_max_s", o.d_max_s},
          {"offset_m", o.offset_m},          {"one_foray_per_batch", o.one_foray_per_batch},
          {"seed", o.seed},                  {"forays", o.train_forays}};
  // Additions to the paper appear only when used, so older checkpoints still resume.
  if (s.cross_drive_radius_m > 0) {
    j["cross_drive"] = {{"radius_m", s.cross_drive_radius_m}, {"share", o.cross_drive_share}};
  }
  if (s.init) {
    j["init_from"] = {{"dir", o.init_from}, {"model_id", s.init->info.model_id}};
  }
  if (o.look_alikes.enabled()) {
    j["look_alikes"] = {{"share", o.look_alikes.share},
                        {"min_separation_m", o.look_alikes.min_separation_m},
                        {"per_scan", o.look_alikes.per_scan},
                        {"per_instance", BatchSampler::kLookAlikesPerInstance}};
  }
  if (o.augment.enabled()) {
    j["augment"] = {{"gain_db", o.augment.gain_db},
                    {"contrast", o.augment.contrast},
                    {"occluders", o.augment.occluders},
                    {"occluder_m", {o.augment.occluder_min_m, o.augment.occluder_max_m}}};
  }
  return j;
}

absl::Status WriteText(const std::string& path, const std::string& text) {
  return Env::Default()->WriteFileAtomically(path, text);
}

}  // namespace

absl::Status ValidateTrainOptions(const TrainOptions& options) {
  return PrepareSetup(options).status();
}

absl::StatusOr<TrainResult> Train(const TrainOptions& o) {
  const auto wall_start = std::chrono::steady_clock::now();
  auto setup_or = PrepareSetup(o);
  if (!setup_or.ok()) return setup_or.status();
  Setup& setup = *setup_or;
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

  const json config = ConfigJson(o, setup);
  Checkpoint checkpoint(o.out_dir);
  int epochs_done = 0;
  std::vector<double> epoch_losses;
  std::vector<StepRow> rows;
  // The initial weights' score: the baseline every validation is read against
  // (recorded in model.json and drawn on the curve, not a candidate for the kept
  // weights). A fresh run measures it; a resumed one has it from the checkpoint.
  std::optional<ValidationScore> initial_score;
  if (o.resume && checkpoint.exists()) {
    if (auto s = checkpoint.Load(*net, optimizer, config, &epochs_done, &epoch_losses, &rows,
                                 &initial_score);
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
  // validation of this run.
  auto validate = [&](StepRow* row) -> absl::Status {
    const StepRow* previous_best = BestRow(rows);
    const double to_beat = previous_best ? previous_best->validation.recall1_all : -1;
    auto score = score_now();
    if (!score.ok()) return score.status();
    if (score->recall1_all > to_beat) {
      if (auto s = model::SaveWeights(*net, best_weights); !s.ok()) return s;
    }
    row->validated = true;
    row->validation = *score;
    ++result.validations;
    return absl::OkStatus();
  };
  if (setup.validator && first_step == 0 && first_step < end_step) {
    auto score = score_now();
    if (!score.ok()) return score.status();
    initial_score = *score;
    if (o.show_progress) {
      std::fprintf(stderr, "initial weights: held-out Recall@1 %.3f (rpt %.3f, rev %.3f)\n",
                   score->recall1_all, score->recall1_rpt, score->recall1_rev);
    }
  }
  if (initial_score) {
    result.initial_recall1_all = initial_score->recall1_all;
    result.initial_recall1_rpt = initial_score->recall1_rpt;
    result.initial_recall1_rev = initial_score->recall1_rev;
  }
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
      auto embeddings = net->forward(x, /*stochastic=*/true);
      auto loss = InstanceLoss(embeddings, o.temperature);
      optimizer.zero_grad();
      loss.backward();
      optimizer.step();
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
                                    initial_score);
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
  if (best != nullptr) {
    if (auto s = model::LoadWeights(*net, best_weights); !s.ok()) return s;
    result.best_step = best->step;
    result.best_recall1_all = best->validation.recall1_all;
    result.best_recall1_rpt = best->validation.recall1_rpt;
    result.best_recall1_rev = best->validation.recall1_rev;
  }
  model::ModelManifest manifest = served;
  json training = config;
  training["epochs"] = epochs_done;
  training["steps"] = static_cast<int64_t>(rows.size());
  training["epoch_losses"] = epoch_losses;
  training["device"] = o.device;
  if (best != nullptr) {
    json& validation = training["validation"];
    validation = ScoreJson(best->validation);
    // One pair is recorded as before (strings); several as lists.
    if (o.val_maps.size() == 1) {
      validation["map"] = o.val_maps.front();
      validation["query"] = o.val_queries.front();
    } else {
      validation["map"] = o.val_maps;
      validation["query"] = o.val_queries;
    }
    validation["best_step"] = best->step;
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
