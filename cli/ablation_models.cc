#include "cli/ablation_models.h"

#include <algorithm>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "lib/common/env.h"
#include "lib/common/lateral_pixels.h"
#include "lib/model/composite_embedder.h"
#include "lib/model/model_manifest.h"
#include "lib/model/network_config.h"

namespace radarplace::cli {
namespace {

bool HasModel(const std::string& dir) {
  return std::filesystem::exists(dir + "/" + model::kManifestFile);
}

// Trains one network into o.out_dir, or keeps the one there when reusing; `*trained_now`
// says which.
absl::Status TrainOrReuse(const train::TrainOptions& o, bool reuse, const std::string& label,
                          std::vector<std::string>* lines, bool* trained_now) {
  *trained_now = false;
  if (reuse && HasModel(o.out_dir)) {
    lines->push_back(absl::StrCat("- ", label, ": reused ", o.out_dir));
    return absl::OkStatus();
  }
  *trained_now = true;
  std::fprintf(stderr, "== training %s\n", label.c_str());
  auto trained = train::Train(o);
  if (!trained.ok()) return trained.status();
  // Epoch means, in order; the per-step curve is in the model's train_log.csv.
  std::vector<std::string> means;
  for (double loss : trained->epoch_losses) means.push_back(absl::StrFormat("%.3f", loss));
  std::string line = absl::StrCat("- ", label, ": ", trained->steps_done,
                                  " steps, mean loss per epoch ", absl::StrJoin(means, ", "),
                                  " (steps in ", o.out_dir, "/train_log.csv), ",
                                  static_cast<int>(trained->seconds), " s");
  if (trained->best_step >= 0) {
    absl::StrAppend(&line, ", weights of step ", trained->best_step + 1, " kept (best validation)");
  }
  lines->push_back(std::move(line));
  return absl::OkStatus();
}

// Gives the model in `dir` the served lateral search, in its model.json.
absl::Status SetServedLateral(const std::string& dir, double lateral_m) {
  auto manifest = model::ReadManifest(dir);
  if (!manifest.ok()) return manifest.status();
  if (manifest->info.query_lateral_m == lateral_m) return absl::OkStatus();
  manifest->info.query_lateral_m = lateral_m;
  return model::WriteManifest(dir, *manifest);
}

}  // namespace

std::string MemberFolder(const std::string& strategy_dir, double resolution) {
  return absl::StrCat(strategy_dir, "-", absl::StrFormat("%g", resolution), "m");
}

absl::Status CheckStrategyModelOptions(const StrategyModelOptions& options,
                                       const std::string& preset) {
  auto config = model::PresetConfig(preset);
  if (!config.ok()) return config.status();
  const std::vector<double>& resolutions = options.resolutions;
  std::vector<model::ModelInfo> members;
  for (size_t k = 0; k < resolutions.size(); ++k) {
    const double r = resolutions[k];
    if (!(r > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--resolutions: expected metres per pixel > 0, got ", r));
    }
    for (size_t j = 0; j < k; ++j) {
      if (resolutions[j] == r) {
        return absl::InvalidArgumentError(
            absl::StrCat("--resolutions: ", r, " is given twice (one network per pixel size)"));
      }
    }
    model::ModelInfo info;
    info.model_id = absl::StrCat("network at ", r, " m/px");
    info.backbone = config->backbone;
    info.width = config->width;
    info.metres_per_pixel = r;
    info.dim = config->dim;
    members.push_back(std::move(info));
  }
  if (members.size() >= 2) {
    if (auto layout = model::PlanComposite(members); !layout.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--resolutions: ", layout.status().message()));
    }
  }
  if (options.served_lateral_m) {
    const double finest = resolutions.empty()
                              ? config->metres_per_pixel
                              : *std::min_element(resolutions.begin(), resolutions.end());
    if (!ValidLateralDistance(*options.served_lateral_m, config->width, finest)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--served-lateral: ",
          LateralDistanceError(*options.served_lateral_m, config->width, finest)));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> MakeStrategyModel(const train::TrainOptions& o,
                                              const StrategyModelOptions& options,
                                              std::vector<std::string>* lines) {
  if (options.resolutions.size() < 2) {
    train::TrainOptions one = o;
    if (options.resolutions.size() == 1) one.metres_per_pixel = options.resolutions[0];
    bool trained = false;
    if (auto s = TrainOrReuse(one, options.reuse, o.strategy, lines, &trained); !s.ok()) return s;
    if (options.served_lateral_m) {
      if (auto s = SetServedLateral(o.out_dir, *options.served_lateral_m); !s.ok()) return s;
    }
    return o.out_dir;
  }
  std::vector<std::string> member_dirs;
  bool any_trained = false;
  for (double r : options.resolutions) {
    train::TrainOptions member = o;
    member.metres_per_pixel = r;
    member.out_dir = MemberFolder(o.out_dir, r);
    const std::string label = absl::StrCat(o.strategy, " at ", absl::StrFormat("%g", r), " m/px");
    bool trained = false;
    if (auto s = TrainOrReuse(member, options.reuse, label, lines, &trained); !s.ok()) return s;
    any_trained = any_trained || trained;
    member_dirs.push_back(member.out_dir);
  }
  // A composite is reused only when all its networks were: it holds copies of them.
  if (options.reuse && !any_trained && HasModel(o.out_dir)) {
    lines->push_back(absl::StrCat("- ", o.strategy, ": reused the composite ", o.out_dir));
    return o.out_dir;
  }
  // A composite left by an earlier run joins networks that were since retrained.
  if (auto s = Env::Default()->RemoveAll(o.out_dir); !s.ok()) return s;
  model::ComposeOptions compose;
  compose.query_lateral_m = options.served_lateral_m;
  auto manifest = model::WriteCompositeModel(member_dirs, o.out_dir, compose);
  if (!manifest.ok()) return manifest.status();
  lines->push_back(absl::StrCat("- ", o.strategy, ": composite ", manifest->info.model_id, " of ",
                                absl::StrJoin(member_dirs, ", ")));
  return o.out_dir;
}

}  // namespace radarplace::cli
