// radarplace fit-projection: learns the PCA projection a map server's compact routes
// store families in (lib/place/family_projection.h), from the model's embeddings of
// training forays, and writes it into the model folder (or --out).
#include <cstdio>
#include <filesystem>

#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/embed_foray.h"
#include "lib/model/default_model.h"
#include "lib/model/embedder.h"
#include "lib/place/family_projection.h"
#include "lib/radar/foray.h"

namespace radarplace::cli {
namespace {

int RunFitProjection(const std::vector<std::string>& args) {
  ArgParser parser("radarplace fit-projection",
                   "Fits the PCA projection for compact route families (radarplace-server "
                   "--compact-families) on a model's embeddings of training forays.");
  parser.Option("model", "DIR", "model folder (default: the shipped model)")
      .List("forays", "DIR", "training forays to embed (never the evaluation city)", true)
      .Option("dim", "K", "components kept (k ≤ the model's d)", "64")
      .Flag("whiten", "search on whitened components (divides each by √λ)")
      .Option("out", "FILE", "where to write (default: <model>/projection.bin)")
      .Option("threads", "N", "decode/convert workers", "2")
      .Flag("quiet", "no progress bars");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  auto dim = parser.GetInt("dim");
  auto threads = parser.GetInt("threads");
  if (!dim.ok() || *dim < 1) return parser.UsageError("--dim: expected a positive integer");
  if (!threads.ok() || *threads < 1) {
    return parser.UsageError("--threads: expected a positive integer");
  }
  const std::string model_dir = parser.Has("model") ? parser.Get("model") : model::DefaultModelDir();
  auto embedder = model::LoadEmbedder(model_dir);
  if (!embedder.ok()) return parser.Failure(embedder.status());
  const model::ModelInfo& info = (*embedder)->info();
  if (*dim > info.dim) {
    return parser.UsageError("--dim: " + std::to_string(*dim) +
                             " exceeds the model's embedding length " + std::to_string(info.dim));
  }

  std::vector<float> means;
  int64_t rows = 0;
  for (const std::string& dir : parser.GetList("forays")) {
    auto foray = radar::Foray::Open(dir);
    if (!foray.ok()) return parser.Failure(foray.status());
    eval::EmbedForayOptions eo;
    eo.search = eval::ServedQuerySearch(info);  // queries are projected at every view tried
    eo.threads = static_cast<int>(*threads);
    eo.show_progress = !parser.GetBool("quiet");
    eo.label = std::filesystem::path(dir).filename().string();
    auto embedded = eval::EmbedForay(*foray, **embedder, eo);
    if (!embedded.ok()) return parser.Failure(embedded.status());
    means.insert(means.end(), embedded->mean.begin(), embedded->mean.end());
    rows += embedded->rows * embedded->views;
  }
  place::ProjectionFitOptions fit;
  fit.out_dim = static_cast<int>(*dim);
  fit.whiten = parser.GetBool("whiten");
  auto projection = place::FamilyProjection::Fit(info.model_id, info.dim, means.data(), rows, fit);
  if (!projection.ok()) return parser.Failure(projection.status());
  const std::string out = parser.Has("out")
                              ? parser.Get("out")
                              : (std::filesystem::path(model_dir) / place::FamilyProjection::kFileName)
                                    .string();
  if (auto s = projection->Save(out); !s.ok()) return parser.Failure(s);
  std::printf("projection: %d → %d dims%s, fit on %lld embeddings, %.1f%% of their variance "
              "kept, model %s\nwrote %s\n",
              info.dim, projection->out_dim(), fit.whiten ? " (whitened)" : "",
              static_cast<long long>(rows), 100 * projection->explained_variance(),
              info.model_id.c_str(), out.c_str());
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(fit_projection, "fit-projection",
                   "fit the PCA projection for compact route families",
                   radarplace::cli::RunFitProjection);
