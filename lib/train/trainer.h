// Unsupervised training of the radar embedding network (paper §III):
// batches of instance pairs drawn from radar forays by one of the batch strategies
// vR / vT / vTR / vTR2, Ye et al.'s invariant & spreading instance loss, Adam.
//
// This header is deliberately free of libtorch so that tools (e.g. `radarplace
// ablation`) can train models without compiling torch headers.
//
// Thread-safety: Train() may be called from any thread but uses libtorch's global
// intra-op thread count and RNG; do not run two trainings concurrently in one process.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/train/condition_augment.h"
#include "lib/train/look_alikes.h"
#include "lib/train/validation.h"

namespace radarplace::train {

struct TrainOptions {
  // Foray directories (Oxford or MulRan layout) that training samples from. Required.
  std::vector<std::string> train_forays;
  // Output folder: receives the model (model.json + weights), checkpoints, train_log.csv
  // and loss_curve.png. Created if missing. Required.
  std::string out_dir;

  std::string strategy = "vTR2";  // "vR", "vT", "vTR" or "vTR2"
  // "ring" (heading-invariant polar trunk, W=128, 1.0 m/px, d=256, projection head),
  // "lite" (W=128, 1.0 m/px, narrow VGG-style, d=256) or "paper" (VGG-19, W=256,
  // 0.5 m/px, d=4096). The fields below override the preset when set (non-empty / > 0).
  std::string preset = "lite";
  std::string backbone;            // "vgg19", "resnet152", "lite" or "ring"
  std::string head;                // "classifier" or "projection"
  int width = 0;                   // W
  double metres_per_pixel = 0;     // Cartesian resolution
  int dim = 0;                     // d
  double dropout = -1;             // p of the head's two dropouts; < 0: the preset's
                                   // (paper 0.5; lite 0.1, since at d=256 p=0.5 kept the
                                   // loss flat for the first hundreds of steps)

  int epochs = 10;
  int steps_per_epoch = 0;         // 0 = ceil(scans in all forays / batch)
  int batch = 12;                  // instances per batch (2·batch images through the net)
  double learning_rate = 3e-4;     // Adam
  // Weight averaging (an addition to the paper; weight_average.h): 0 = off; else the
  // decay in (0, 1) of a moving average of the weights, updated after every step. The
  // average is what validation scores and what the model folder keeps (the best
  // validated average; the last one without validation). 0.998 averages about the last
  // 500 steps.
  double weight_average_decay = 0;
  // A loss on the families (an addition to the paper; family_loss.h): this weight times
  // the instance loss on negative KL between the batch's closed-form families, added to
  // the instance loss on the embeddings. 0 = off. Needs the projection head.
  double family_loss_weight = 0;
  // With the family loss: detach the families' means in it, so that its gradient reaches
  // the weights only through the closed-form variances and the embeddings are trained by
  // the instance loss alone. Off: both the means and the variances.
  bool family_loss_variances_only = false;
  double temperature = 0.1;        // τ of the instance loss
  double d_min_s = 2.0;            // vT/vTR positive window (0, d_min], vTR2 partner [d_min, d_max]
  double d_max_s = 6.0;
  // Positives are also shifted by up to ± offset_m in x and y on the Cartesian image (an
  // addition to the paper, for tolerance to a lane's lateral offset); 0 = the paper's.
  double offset_m = 0;
  // Every batch from one foray (see BatchSampler::Create); false = the paper's sampling.
  bool one_foray_per_batch = false;
  // Cross-drive positives (batch_sampler.h; an addition to the paper that uses the
  // forays' ground-truth poses): a share of the positives is another foray's scan within
  // this radius of the anchor, turned to its heading. Forays in one parent folder are
  // one area (one pose frame); forays of different folders are never each other's
  // positives. 0 = the paper's temporal positives only.
  double cross_drive_radius_m = 0;
  double cross_drive_share = 0.5;
  // With a radius > 0: false makes a foray without ground-truth poses an error (naming
  // it); true turns cross-drive positives off for the run instead, says so on stderr and
  // records no cross_drive in model.json (the shipped recipe's default, for a user's own
  // forays that have no poses).
  bool cross_drive_optional = false;
  // Drive-to-drive variation (gain, contrast, occluders) added to every training image on
  // its own (condition_augment.h; an addition to the paper); all zero = the paper's.
  ConditionAugmentOptions augment;
  // Start from the weights of this model folder (fine-tuning) instead of the seed's random
  // ones. Its network (backbone, head, W, resolution, d, dropout) must be this run's;
  // errors name the field that differs. "" = random initial weights. Validation's
  // "initial weights" score is then that model's.
  std::string init_from;
  // Look-alike negatives (look_alikes.h; an addition to the paper that needs the forays'
  // ground-truth poses, as cross-drive positives do). Mined once, before the first step,
  // with the starting weights (init_from's, else the random ones), so a resumed run
  // draws the batches an uninterrupted one would. share 0 = off.
  LookAlikeOptions look_alikes;
  // ModelInfo::query_headings of the model (1, 2 or 4): the headings its queries are
  // searched at, by validation here and by the map service and eval afterwards.
  int query_headings = 1;
  // ModelInfo::query_lateral_m: the lateral search of its queries (0 = none), likewise.
  double query_lateral_m = 0;
  // The lateral search the finished model.json records when the model is served with
  // another one than validation scores with (a wide search costs validation 3x, and the
  // shipped networks are chosen without one). Unset: query_lateral_m.
  std::optional<double> served_lateral_m;
  uint64_t seed = 1;               // same seed + same data ⇒ same model (on one device)

  std::string device = "cpu";      // "cpu" or "cuda"
  int threads = 0;                 // libtorch intra-op threads; 0 = all cores
  int loader_threads = 2;          // background threads decoding/rolling/remapping scans
  int prefetch_batches = 4;        // bounded queue of prepared batches
  // Decoded scans kept in memory (cropped to the image's range), shared by the forays
  // in proportion to their scans; 0 = decode every use; -1 = enough for every training
  // scan, at most half the memory this process may use (UsableMemoryBytes).
  // A miss costs a PNG decode on a loader thread, which on a small machine takes CPU
  // from the network (on 2 cores, decoding every use halves the training rate).
  int cache_mb = -1;
  bool resume = false;             // continue from out_dir/checkpoint if present
  // Held-out validation pairs val_maps[i] / val_queries[i] (as many of each, or none;
  // see validation.h), pooled: scored every `validate_every` steps and after the last,
  // logged in train_log.csv and the loss curve; the model folder then keeps the weights
  // that scored best (ties: the earlier step).
  std::vector<std::string> val_maps;
  std::vector<std::string> val_queries;
  int validate_every = 0;          // steps; 0 = at the end of every epoch
  // The validation maps may be training forays; the queries never (a drive held out of
  // training against a taught one, held_out_validation.h). Recorded in model.json.
  bool validation_maps_trained = false;
  // With validation: the starting weights (random, or init_from's) compete with the
  // validated steps for what the model folder keeps, and win ties. A run that only lost
  // ground on the held-out pair then writes its starting weights instead of worse ones
  // (TrainResult::kept_initial). Off here so that an ablation's rows stay the strategies'
  // own training; `radarplace train` turns it on unless told not to.
  bool initial_candidate = false;
  bool show_progress = true;       // progress bar / periodic lines on stderr

  // Optional: called after every step (epoch, global step, loss). Runs on the
  // training thread; keep it cheap.
  std::function<void(int epoch, int64_t step, double loss)> on_step;
};

struct TrainResult {
  std::string model_dir;           // == options.out_dir; LoadEmbedder(model_dir) reads it
  std::string model_id;            // the saved model's id (model::NativeModelId)
  int epochs_done = 0;             // epochs completed in total (including resumed ones)
  int64_t steps_done = 0;          // optimiser steps in total
  double first_loss = 0;           // mean loss of the first epoch run
  double final_loss = 0;           // mean loss of the last epoch
  std::vector<double> epoch_losses;  // mean loss per epoch (including resumed ones)
  double seconds = 0;              // wall time of this call
  double scans_per_second = 0;     // images through the network per second of training
  size_t cache_budget_bytes = 0;   // the scan cache's budget this call ran with
  int64_t cache_hits = 0;          // scans served from the cache (this call)
  int64_t cache_misses = 0;        // scans decoded from disk (this call)
  // With validation: the step (0-based) whose weights the model folder holds, and its
  // held-out score (kept_score); best_step is -1 without validation.
  int64_t best_step = -1;
  ValidationScore kept_score;
  // initial_candidate and no validated step beat the starting weights: the model folder
  // holds them, best_step is -1 and kept_score is their score.
  bool kept_initial = false;
  // With validation on a fresh run (or one resumed from it): the initial weights'
  // held-out score; empty when no validation pair was given.
  std::optional<ValidationScore> initial;
  int validations = 0;             // validations run by this call
};

// Checks options and forays (flags, strategies, windows against the forays' timestamps)
// without training. Train() calls it first; the CLI calls it to fail fast.
absl::Status ValidateTrainOptions(const TrainOptions& options);

// Trains (or resumes) and writes the model folder. Errors: invalid options, unreadable
// forays or scans, a foray too short for the strategy's windows, I/O failures.
absl::StatusOr<TrainResult> Train(const TrainOptions& options);

}  // namespace radarplace::train
