// radarplace compose: joins trained models that see a scan at different scales into one
// composite model folder (lib/model/composite_embedder.h), which every service and tool
// then loads like any model.
#include <cstdio>

#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/model/composite_embedder.h"

namespace radarplace::cli {
namespace {

int RunCompose(const std::vector<std::string>& args) {
  ArgParser parser("radarplace compose",
                   "Join model folders into one composite model: its input is one image at the "
                   "finest member's pixel size, each member sees the centre at its own, and "
                   "the families are joined (KL adds up over the members).");
  parser.List("members", "DIR", "model folders, at least two (e.g. 1 m/px and 2 m/px)", true)
      .Option("out", "DIR", "the composite model folder to write (new or empty)", "", true)
      .Option("query-headings", "H", "the composite's query headings (default: the first member's)")
      .Option("query-lateral", "M",
              "the composite's lateral search in metres (default: the first member's)")
      .Option("families", "KIND",
              "the composite's default families: sampled or closed_form (default: the first "
              "member's)")
      .Flag("no-check", "do not load the composite and embed one image before moving it into place");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  const std::vector<std::string> members = parser.GetList("members");
  if (members.size() < 2) {
    return parser.UsageError("--members: expected at least 2 model folders, got " +
                             std::to_string(members.size()));
  }
  model::ComposeOptions options;
  if (parser.Has("query-headings")) {
    auto h = parser.GetInt("query-headings");
    if (!h.ok() || !model::ValidQueryHeadings(static_cast<int>(*h))) {
      return parser.UsageError("--query-headings: expected 1, 2 or 4, got " +
                               parser.Get("query-headings"));
    }
    options.query_headings = static_cast<int>(*h);
  }
  if (parser.Has("query-lateral")) {
    auto m = parser.GetDouble("query-lateral");
    if (!m.ok()) {
      return parser.UsageError("--query-lateral: expected metres, got " +
                               parser.Get("query-lateral"));
    }
    options.query_lateral_m = *m;
  }
  if (parser.Has("families")) {
    if (!model::ValidFamilies(parser.Get("families"))) {
      return parser.UsageError("--families: expected sampled or closed_form, got " +
                               parser.Get("families"));
    }
    options.families = parser.Get("families");
  }
  options.check = !parser.GetBool("no-check");
  const std::string out = parser.Get("out");
  auto manifest = model::WriteCompositeModel(members, out, options);
  if (!manifest.ok()) return parser.Failure(manifest.status());
  const model::ModelInfo& info = manifest->info;
  std::printf("composite:  %s (model %s)\n", out.c_str(), info.model_id.c_str());
  std::printf("input:      %d x %d pixels of %g m\n", info.width, info.width, info.metres_per_pixel);
  std::printf("dimensions: %d\n", info.dim);
  std::printf("query:      %d heading(s), lateral %g m\n", info.query_headings, info.query_lateral_m);
  std::printf("families:   %s\n", info.families.c_str());
  for (size_t k = 0; k < manifest->members.size(); ++k) {
    std::printf("member %zu:   %s/%s (from %s)\n", k + 1, out.c_str(), manifest->members[k].c_str(),
                members[k].c_str());
  }
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(compose, "compose",
                   "join models of different scales into one composite model folder",
                   radarplace::cli::RunCompose);
