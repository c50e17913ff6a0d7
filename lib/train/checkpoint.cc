#include "lib/train/checkpoint.h"

#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "lib/model/model_folder.h"

namespace radarplace::train {

namespace fs = std::filesystem;
using json = nlohmann::json;

bool Checkpoint::exists() const { return fs::exists(dir_ + "/state.json"); }

absl::Status Checkpoint::Save(model::EmbeddingNetImpl& net, torch::optim::Adam& optimizer,
                              const json& config, int epochs_done,
                              const std::vector<double>& epoch_losses,
                              const std::vector<StepRow>& rows,
                              const std::optional<ValidationScore>& initial,
                              const WeightAverage* average) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return absl::InternalError(absl::StrCat(dir_, ": ", ec.message()));
  if (auto s = model::SaveWeights(net, dir_ + "/weights.pt"); !s.ok()) return s;
  if (fs::exists(best_)) {
    fs::copy_file(best_, dir_ + "/best_weights.pt", fs::copy_options::overwrite_existing, ec);
    if (ec) return absl::InternalError(absl::StrCat(dir_, "/best_weights.pt: ", ec.message()));
  }
  if (average != nullptr) {
    if (auto s = average->Save(dir_ + "/weight_average.pt"); !s.ok()) return s;
  }
  try {
    torch::save(optimizer, dir_ + "/optimizer.pt");
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat(dir_, "/optimizer.pt: ", e.what_without_backtrace()));
  }
  json j = {{"config", config}, {"epochs_done", epochs_done}, {"epoch_losses", epoch_losses}};
  json r = json::array();
  for (const auto& row : rows) r.push_back(RowJson(row));
  j["steps"] = r;
  if (initial) j["initial_validation"] = ScoreJson(*initial);
  // Written last: its presence marks the checkpoint complete.
  return Env::Default()->WriteFileAtomically(dir_ + "/state.json", j.dump() + "\n");
}

absl::Status Checkpoint::Load(model::EmbeddingNetImpl& net, torch::optim::Adam& optimizer,
                              const json& config, int* epochs_done,
                              std::vector<double>* epoch_losses, std::vector<StepRow>* rows,
                              std::optional<ValidationScore>* initial,
                              WeightAverage* average) {
  const std::string path = dir_ + "/state.json";
  std::ifstream in(path);
  json j;
  try {
    j = json::parse(in);
    if (j.at("config") != config) {
      return absl::FailedPreconditionError(absl::StrCat(
          path, ": checkpoint was made with different settings; expected ", config.dump(),
          ", found ", j.at("config").dump()));
    }
    *epochs_done = j.at("epochs_done").get<int>();
    *epoch_losses = j.at("epoch_losses").get<std::vector<double>>();
    rows->clear();
    for (const auto& r : j.at("steps")) rows->push_back(RowFromJson(r));
    initial->reset();
    if (j.contains("initial_validation")) *initial = ScoreFromJson(j.at("initial_validation"));
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": unreadable checkpoint state: ", e.what()));
  }
  if (auto s = model::LoadWeights(net, dir_ + "/weights.pt"); !s.ok()) return s;
  if (average != nullptr) {
    if (auto s = average->Load(dir_ + "/weight_average.pt"); !s.ok()) return s;
  }
  std::error_code ec;
  if (fs::exists(dir_ + "/best_weights.pt")) {
    fs::copy_file(dir_ + "/best_weights.pt", best_, fs::copy_options::overwrite_existing, ec);
  } else {
    fs::remove(best_, ec);
  }
  if (ec) return absl::InternalError(absl::StrCat(best_, ": ", ec.message()));
  try {
    torch::load(optimizer, dir_ + "/optimizer.pt");
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir_, "/optimizer.pt: ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

}  // namespace radarplace::train
