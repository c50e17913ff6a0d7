#include "lib/eval/recipe.h"

#include <fnmatch.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace radarplace::eval {
namespace {

absl::StatusOr<std::vector<double>> Numbers(const std::string& value, const std::string& where) {
  std::vector<double> out;
  for (absl::string_view tok : absl::StrSplit(value, ' ', absl::SkipWhitespace())) {
    double v;
    if (!absl::SimpleAtod(tok, &v) || !(v >= 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": expected non-negative numbers, got '", tok, "'"));
    }
    out.push_back(v);
  }
  if (out.empty()) return absl::InvalidArgumentError(absl::StrCat(where, ": expected a number"));
  return out;
}

}  // namespace

absl::StatusOr<Recipe> ParseRecipe(const std::string& text, const std::string& path) {
  Recipe r;
  r.path = path;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = absl::StrCat(path, ":", number);
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::string stripped(absl::StripAsciiWhitespace(line));
    if (stripped.empty()) continue;
    const size_t eq = stripped.find('=');
    if (eq == std::string::npos) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": expected 'key = value', got '",
                                                     stripped, "'"));
    }
    const std::string key(absl::StripAsciiWhitespace(stripped.substr(0, eq)));
    const std::string value(absl::StripAsciiWhitespace(stripped.substr(eq + 1)));
    const std::string kw = absl::StrCat(where, ": ", key);
    if (key == "name") r.name = value;
    else if (key == "dataset") r.dataset = value;
    else if (key == "map") r.map = value;
    else if (key == "query") r.query = value;
    else if (key == "train") {
      r.train_patterns.clear();
      for (absl::string_view p : absl::StrSplit(value, ' ', absl::SkipWhitespace())) {
        r.train_patterns.emplace_back(p);
      }
    } else if (key == "boundaries_m") {
      auto v = Numbers(value, kw);
      if (!v.ok()) return v.status();
      r.eval.boundaries_m = *v;
    } else if (key == "recall_at_n_boundary_m" || key == "rpt_max_heading_deg" ||
               key == "sc_candidates") {
      auto v = Numbers(value, kw);
      if (!v.ok()) return v.status();
      if (v->size() != 1) return absl::InvalidArgumentError(absl::StrCat(kw, ": expected one number"));
      if (key == "recall_at_n_boundary_m") r.eval.recall_at_n_boundary_m = (*v)[0];
      else if (key == "rpt_max_heading_deg") r.eval.rpt_max_heading_deg = (*v)[0];
      else r.sc_candidates = static_cast<int>((*v)[0]);
    } else {
      return absl::InvalidArgumentError(absl::StrCat(where, ": unknown key '", key, "'"));
    }
  }
  if (r.map.empty() || r.query.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": needs both 'map' and 'query'"));
  }
  return r;
}

absl::StatusOr<Recipe> ReadRecipe(const std::string& path) {
  std::ifstream f(path);
  if (!f) return absl::NotFoundError(absl::StrCat(path, ": cannot open recipe"));
  std::stringstream ss;
  ss << f.rdbuf();
  return ParseRecipe(ss.str(), path);
}

absl::StatusOr<ResolvedRecipe> ResolveRecipe(const Recipe& recipe, const std::string& data_root,
                                             bool need_train) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(data_root, ec)) {
    return absl::NotFoundError(absl::StrCat(data_root, ": data root is not a directory"));
  }
  ResolvedRecipe out;
  out.map_dir = (fs::path(data_root) / recipe.map).string();
  out.query_dir = (fs::path(data_root) / recipe.query).string();
  for (const auto& [what, dir] : {std::pair{"map", out.map_dir}, std::pair{"query", out.query_dir}}) {
    if (!fs::is_directory(dir, ec)) {
      return absl::NotFoundError(absl::StrCat(recipe.path, ": ", what, " foray ", dir,
                                              " not found under the data root"));
    }
  }
  for (const auto& entry : fs::directory_iterator(data_root, ec)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (name == recipe.map || name == recipe.query) continue;
    for (const std::string& p : recipe.train_patterns) {
      if (fnmatch(p.c_str(), name.c_str(), 0) == 0) {
        out.train_dirs.push_back(entry.path().string());
        break;
      }
    }
  }
  std::sort(out.train_dirs.begin(), out.train_dirs.end());
  if (need_train && out.train_dirs.empty()) {
    std::string patterns;
    for (const auto& p : recipe.train_patterns) absl::StrAppend(&patterns, " ", p);
    return absl::NotFoundError(absl::StrCat(recipe.path, ": no training forays under ", data_root,
                                            " match", patterns.empty() ? " (none given)" : patterns));
  }
  return out;
}

}  // namespace radarplace::eval
