#include "lib/train/training_setup.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "lib/common/lateral_pixels.h"
#include "lib/common/system_memory.h"
#include "lib/model/embedder.h"
#include "lib/radar/scan_cache.h"
#include "lib/train/init_model.h"
#include "lib/train/look_alikes.h"

namespace radarplace::train {
namespace {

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

}  // namespace

// The scan cache's budget: the option, or with -1 room for every scan (plus the
// cache's per-entry bookkeeping) up to half the memory this process may use. Misses
// cost a PNG decode each, which takes a core from the network on a small machine: two
// benchmark cities (10,600 scans of 0.84 MB cropped for the lite geometry) need 8.9 GB,
// and a quarter of 24 GiB held two thirds of them (66 % hits over a 2,500-step run).
size_t ScanCacheBudget(const TrainOptions& o, const TrainingSetup& setup) {
  if (o.cache_mb >= 0) return static_cast<size_t>(o.cache_mb) << 20;
  constexpr size_t kEntryOverhead = 256;
  // Sized from the first scan: forays of one sensor share a shape. A larger sensor's
  // forays would fill it sooner (LRU then evicts; results do not change).
  const size_t everything = setup.total_scans * (setup.cropped_scan_bytes + kEntryOverhead);
  const size_t usable = UsableMemoryBytes();
  constexpr size_t kUnknownMachineBudget = size_t{1} << 30;  // memory size unreadable
  return std::min(everything, usable > 0 ? usable / 2 : kUnknownMachineBudget);
}

absl::StatusOr<TrainingSetup> PrepareTrainingSetup(const TrainOptions& o) {
  TrainingSetup setup;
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
  // 0 epochs writes the run's initial weights untrained: the baseline a run is read against.
  if (o.epochs < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "epochs: expected >= 0 (0: write the initial weights untrained), got ", o.epochs));
  }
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
  if (o.served_lateral_m &&
      !ValidLateralDistance(*o.served_lateral_m, config->width, config->metres_per_pixel)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "served-lateral: ",
        LateralDistanceError(*o.served_lateral_m, config->width, config->metres_per_pixel)));
  }
  if (!(o.learning_rate > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("lr: expected > 0, got ", o.learning_rate));
  }
  if (!(o.weight_average_decay >= 0 && o.weight_average_decay < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "weight-average: expected a decay in [0, 1) (0: off), got ", o.weight_average_decay));
  }
  if (!(o.family_loss_weight >= 0) || !std::isfinite(o.family_loss_weight)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "family-loss: expected a weight >= 0 (0: off), got ", o.family_loss_weight));
  }
  if (o.family_loss_variances_only && !(o.family_loss_weight > 0)) {
    return absl::InvalidArgumentError(
        "family-loss-variances-only: needs a family loss (--family-loss W with W > 0)");
  }
  if (o.family_loss_weight > 0 && !model::HeadHasClosedFormFamilies(config->head)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "family-loss: the families' closed form needs the projection head, got head ",
        config->head));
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
  if (o.validate_every < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("validate_every: expected >= 0 steps, got ", o.validate_every));
  }
  // Validator::Open refuses lists of different lengths, one of them empty included.
  if (!o.val_maps.empty() || !o.val_queries.empty()) {
    auto validator =
        Validator::Open(o.val_maps, o.val_queries, o.train_forays, o.validation_maps_trained);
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

nlohmann::json TrainingConfigJson(const TrainOptions& o, const TrainingSetup& s) {
  nlohmann::json j = {{"backbone", s.config.backbone},   {"head", s.config.head},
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
  if (o.initial_candidate && s.validator) j["initial_candidate"] = true;
  if (o.weight_average_decay > 0) j["weight_average_decay"] = o.weight_average_decay;
  if (o.family_loss_weight > 0) j["family_loss_weight"] = o.family_loss_weight;
  if (o.family_loss_variances_only) j["family_loss_variances_only"] = true;
  if (o.augment.enabled()) {
    j["augment"] = {{"gain_db", o.augment.gain_db},
                    {"contrast", o.augment.contrast},
                    {"occluders", o.augment.occluders},
                    {"occluder_m", {o.augment.occluder_min_m, o.augment.occluder_max_m}}};
  }
  return j;
}

}  // namespace radarplace::train
