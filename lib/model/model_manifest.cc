#include "lib/model/model_manifest.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "lib/common/lateral_pixels.h"
#include "lib/common/env.h"
#include "lib/model/network_config.h"

namespace radarplace::model {
namespace {

using nlohmann::json;

template <typename T>
absl::Status Field(const json& j, const char* name, const std::string& path, T* out,
                   bool required = true) {
  auto it = j.find(name);
  if (it == j.end()) {
    if (!required) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(path, ": missing field '", name, "'"));
  }
  try {
    *out = it->get<T>();
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": field '", name, "' has the wrong type (", e.what(), ")"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteManifest(const std::string& dir, const ModelManifest& m) {
  json j;
  j["format"] = "radarplace-model";
  j["format_version"] = kManifestVersion;
  j["runtime"] = m.runtime;
  if (!m.weights_file.empty()) j["weights"] = m.weights_file;
  if (!m.torchscript_file.empty()) j["torchscript"] = m.torchscript_file;
  if (!m.members.empty()) j["members"] = m.members;
  j["model_id"] = m.info.model_id;
  j["backbone"] = m.info.backbone;
  j["width"] = m.info.width;
  j["metres_per_pixel"] = m.info.metres_per_pixel;
  j["dim"] = m.info.dim;
  j["dropout"] = m.info.dropout;
  j["head"] = m.info.head;
  j["default_samples"] = m.info.default_samples;
  j["strategy"] = m.info.strategy;
  j["query_headings"] = m.info.query_headings;
  j["query_lateral_m"] = m.info.query_lateral_m;
  j["families"] = m.info.families;
  j["input"] = {{"channels", 1}, {"layout", "NCHW"}, {"range", {0.0, 1.0}},
                {"cartesian", "Oxford SDK radar_polar_to_cartesian, row 0 = ahead"}};
  try {
    j["training"] = json::parse(m.training_json.empty() ? "{}" : m.training_json);
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("training_json is not JSON: ", e.what()));
  }
  const std::string path = dir + "/" + kManifestFile;
  return Env::Default()->WriteFileAtomically(path, j.dump(2) + "\n");
}

absl::StatusOr<ModelManifest> ReadManifest(const std::string& dir) {
  const std::string path = dir + "/" + kManifestFile;
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open (not a model folder?)"));
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not valid JSON: ", e.what()));
  }
  if (!j.is_object()) return absl::InvalidArgumentError(absl::StrCat(path, ": expected an object"));
  ModelManifest m;
  int version = 0;
  if (auto s = Field(j, "format_version", path, &version); !s.ok()) return s;
  if (version != kManifestVersion) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": format_version expected ",
                                                   kManifestVersion, ", got ", version));
  }
  m.weights_file.clear();
  if (auto s = Field(j, "runtime", path, &m.runtime); !s.ok()) return s;
  if (auto s = Field(j, "weights", path, &m.weights_file, false); !s.ok()) return s;
  if (auto s = Field(j, "torchscript", path, &m.torchscript_file, false); !s.ok()) return s;
  if (auto s = Field(j, "model_id", path, &m.info.model_id); !s.ok()) return s;
  if (auto s = Field(j, "backbone", path, &m.info.backbone); !s.ok()) return s;
  if (auto s = Field(j, "width", path, &m.info.width); !s.ok()) return s;
  if (auto s = Field(j, "metres_per_pixel", path, &m.info.metres_per_pixel); !s.ok()) return s;
  if (auto s = Field(j, "dim", path, &m.info.dim); !s.ok()) return s;
  if (auto s = Field(j, "dropout", path, &m.info.dropout); !s.ok()) return s;
  m.info.head = "classifier";  // folders written before heads were selectable
  if (auto s = Field(j, "head", path, &m.info.head, false); !s.ok()) return s;
  if (auto s = Field(j, "default_samples", path, &m.info.default_samples, false); !s.ok()) {
    return s;
  }
  if (auto s = Field(j, "strategy", path, &m.info.strategy, false); !s.ok()) return s;
  m.info.query_headings = 1;  // folders written before heading search
  if (auto s = Field(j, "query_headings", path, &m.info.query_headings, false); !s.ok()) {
    return s;
  }
  if (!ValidQueryHeadings(m.info.query_headings)) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": query_headings expected 1, 2 or 4, got ", m.info.query_headings));
  }
  m.info.query_lateral_m = 0;  // folders written before lateral search
  if (auto s = Field(j, "query_lateral_m", path, &m.info.query_lateral_m, false); !s.ok()) {
    return s;
  }
  if (!ValidLateralDistance(m.info.query_lateral_m, m.info.width, m.info.metres_per_pixel)) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": query_lateral_m ",
        LateralDistanceError(m.info.query_lateral_m, m.info.width, m.info.metres_per_pixel)));
  }
  m.info.families = "sampled";  // folders written before closed-form families
  if (auto s = Field(j, "families", path, &m.info.families, false); !s.ok()) return s;
  if (!ValidFamilies(m.info.families)) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": families expected sampled or closed_form, got ", m.info.families));
  }
  const bool closed_form_capable =
      m.runtime == "composite" ||
      (m.runtime == "native" && HeadHasClosedFormFamilies(m.info.head));
  if (m.info.families == "closed_form" && !closed_form_capable) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": families closed_form needs a native network with the projection head (or a "
              "composite of them), got runtime ",
        m.runtime, ", head ", m.info.head));
  }
  if (m.runtime == "native" && m.weights_file.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": runtime native needs 'weights'"));
  }
  if (m.runtime == "torchscript" && m.torchscript_file.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": runtime torchscript needs 'torchscript'"));
  }
  if (m.runtime == "composite") {
    if (auto s = Field(j, "members", path, &m.members); !s.ok()) return s;
    if (m.members.size() < 2) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": runtime composite needs 'members' to name at least 2 folders, got ",
          m.members.size()));
    }
    for (const std::string& name : m.members) {
      if (name.empty() || name == "." || name == ".." ||
          name.find('/') != std::string::npos) {
        return absl::InvalidArgumentError(absl::StrCat(
            path, ": members: expected a sub-folder name, got '", name, "'"));
      }
    }
  }
  if (m.runtime != "native" && m.runtime != "torchscript" && m.runtime != "composite") {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": runtime expected native, torchscript or composite, got '", m.runtime, "'"));
  }
  if (m.info.width < 1 || m.info.dim < 1 || !(m.info.metres_per_pixel > 0) ||
      m.info.default_samples < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": width, dim, default_samples must be >= 1 and metres_per_pixel > 0"));
  }
  if (auto it = j.find("training"); it != j.end()) m.training_json = it->dump();
  return m;
}

}  // namespace radarplace::model
