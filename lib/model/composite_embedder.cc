#include "lib/model/composite_embedder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <system_error>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/common/env.h"
#include "lib/common/fnv1a.h"
#include "lib/common/lateral_pixels.h"
#include "lib/model/network_config.h"

namespace radarplace::model {
namespace {

namespace fs = std::filesystem;

std::string MemberName(size_t k) { return absl::StrCat("member-", k + 1); }

std::string Describe(const std::vector<ModelInfo>& members, size_t k) {
  return absl::StrCat("member ", k + 1, " (model ", members[k].model_id, ")");
}

class CompositeEmbedder : public Embedder {
 public:
  CompositeEmbedder(ModelInfo info, CompositeLayout layout,
                    std::vector<std::unique_ptr<Embedder>> members)
      : info_(std::move(info)), layout_(std::move(layout)), members_(std::move(members)) {}

  const ModelInfo& info() const override { return info_; }

  absl::StatusOr<std::vector<EmbeddingFamily>> Embed(const float* images, int n,
                                                     const EmbedOptions& options) override {
    if (n < 0) return absl::InvalidArgumentError(absl::StrCat("Embed: n must be >= 0, got ", n));
    if (n > 0 && images == nullptr) return absl::InvalidArgumentError("Embed: images is null");
    auto closed_form = UsesClosedForm(info_, options);
    if (!closed_form.ok()) return closed_form.status();
    EmbedOptions member_options = options;
    // Every member draws the same T, so the joined family is of T samples; or every
    // member's family is in closed form, and so is the joined one.
    member_options.closed_form = *closed_form;
    member_options.samples = *closed_form           ? 0
                             : options.samples > 0 ? options.samples
                                                   : info_.default_samples;
    const float scale = 1.0f / std::sqrt(static_cast<float>(members_.size()));
    const float variance_scale = scale * scale;
    std::vector<EmbeddingFamily> joined(n);
    for (auto& f : joined) {
      f.deterministic.reserve(layout_.dim);
      if (!options.deterministic_only) {
        f.mean.reserve(layout_.dim);
        f.variance.reserve(layout_.dim);
      }
    }
    std::vector<float> member_images;
    for (size_t k = 0; k < members_.size(); ++k) {
      const CompositeMemberView& view = layout_.members[k];
      member_images.resize(static_cast<size_t>(n) * view.width * view.width);
      MemberImages(images, n, layout_.width, view, member_images.data());
      auto families = members_[k]->Embed(member_images.data(), n, member_options);
      if (!families.ok()) {
        return absl::Status(families.status().code(),
                            absl::StrCat("composite member ", k + 1, ": ",
                                         families.status().message()));
      }
      if (static_cast<int>(families->size()) != n) {
        return absl::InternalError(absl::StrCat("composite member ", k + 1, " returned ",
                                                families->size(), " families for ", n,
                                                " images"));
      }
      for (int i = 0; i < n; ++i) {
        const EmbeddingFamily& part = (*families)[i];
        EmbeddingFamily& out = joined[i];
        if (static_cast<int>(part.deterministic.size()) != view.dim ||
            (!options.deterministic_only && (static_cast<int>(part.mean.size()) != view.dim ||
                                             part.variance.size() != part.mean.size()))) {
          return absl::InternalError(absl::StrCat(
              "composite member ", k + 1, ": expected families of ", view.dim,
              " dimensions, got deterministic ", part.deterministic.size(), ", mean ",
              part.mean.size(), ", variance ", part.variance.size()));
        }
        for (float v : part.deterministic) out.deterministic.push_back(v * scale);
        for (float v : part.mean) out.mean.push_back(v * scale);
        for (float v : part.variance) out.variance.push_back(v * variance_scale);
        out.samples = part.samples;
      }
    }
    return joined;
  }

 private:
  ModelInfo info_;
  CompositeLayout layout_;
  std::vector<std::unique_ptr<Embedder>> members_;
};

// The composite's own fields that members do not fix, checked at its geometry.
absl::Status ValidateQuerySearch(const ModelInfo& info) {
  if (!ValidQueryHeadings(info.query_headings)) {
    return absl::InvalidArgumentError(
        absl::StrCat("query_headings: expected 1, 2 or 4, got ", info.query_headings));
  }
  if (!ValidLateralDistance(info.query_lateral_m, info.width, info.metres_per_pixel)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "query_lateral_m: ",
        LateralDistanceError(info.query_lateral_m, info.width, info.metres_per_pixel)));
  }
  if (info.default_samples < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("default_samples: expected >= 1, got ", info.default_samples));
  }
  return absl::OkStatus();
}

// Closed-form families are joined from the members' own, so every member must be able
// to make them.
absl::Status ValidateFamilies(const ModelInfo& info, const std::vector<ModelInfo>& members) {
  if (!ValidFamilies(info.families)) {
    return absl::InvalidArgumentError(
        absl::StrCat("families: expected sampled or closed_form, got ", info.families));
  }
  if (info.families != "closed_form") return absl::OkStatus();
  for (size_t k = 0; k < members.size(); ++k) {
    if (!HeadHasClosedFormFamilies(members[k].head)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "families: closed_form needs every member to have the projection head; ",
          Describe(members, k), " has head ", members[k].head));
    }
  }
  return absl::OkStatus();
}

// What the members fix of a composite's description: its geometry, d, id and kind. The
// rest (query search, default T) stays as `own` has it.
ModelInfo CompositeInfo(ModelInfo own, const std::vector<ModelInfo>& members,
                        const CompositeLayout& layout) {
  own.width = layout.width;
  own.metres_per_pixel = layout.metres_per_pixel;
  own.dim = layout.dim;
  own.model_id = CompositeModelId(members);
  own.backbone = "composite";
  own.head = "";
  own.strategy = "";
  return own;
}

bool SameInput(const ModelInfo& a, const ModelInfo& b) {
  return a.metres_per_pixel == b.metres_per_pixel && a.width == b.width;
}

}  // namespace

absl::StatusOr<CompositeLayout> PlanComposite(const std::vector<ModelInfo>& members) {
  if (members.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("a composite needs at least 2 members, got ", members.size()));
  }
  CompositeLayout layout;
  layout.metres_per_pixel = members[0].metres_per_pixel;
  for (size_t k = 0; k < members.size(); ++k) {
    const ModelInfo& m = members[k];
    if (!(m.metres_per_pixel > 0) || m.width < 1 || m.dim < 1) {
      return absl::InvalidArgumentError(absl::StrCat(
          Describe(members, k), ": expected width and dim >= 1 and metres_per_pixel > 0"));
    }
    layout.metres_per_pixel = std::min(layout.metres_per_pixel, m.metres_per_pixel);
  }
  int64_t width = 0, dim = 0;
  for (size_t k = 0; k < members.size(); ++k) {
    const ModelInfo& m = members[k];
    // The same weights may join at another pixel size or width (an untrained network
    // seeing two scales is the baseline of a trained composite), not twice on one input.
    for (size_t j = 0; j < k; ++j) {
      if (members[j].model_id == m.model_id && SameInput(members[j], m)) {
        return absl::InvalidArgumentError(absl::StrCat(
            Describe(members, k), ": the same model on the same input as member ", j + 1,
            " (a composite joins different networks or scales)"));
      }
    }
    const double ratio = m.metres_per_pixel / layout.metres_per_pixel;
    if (!(ratio <= kMaxCompositeWidth)) {
      return absl::InvalidArgumentError(absl::StrCat(
          Describe(members, k), ": metres_per_pixel ", m.metres_per_pixel, " is ", ratio,
          "x the finest member's ", layout.metres_per_pixel, "; at most ", kMaxCompositeWidth,
          "x can be laid out"));
    }
    const long factor = std::lround(ratio);
    if (factor < 1 || std::abs(ratio - factor) > 1e-6 * ratio) {
      return absl::InvalidArgumentError(absl::StrCat(
          Describe(members, k), ": metres_per_pixel ", m.metres_per_pixel,
          " is not a whole multiple of the finest member's ", layout.metres_per_pixel));
    }
    CompositeMemberView view;
    view.factor = static_cast<int>(factor);
    view.width = m.width;
    view.dim = m.dim;
    layout.members.push_back(view);
    width = std::max<int64_t>(width, int64_t{m.width} * view.factor);
    dim += m.dim;
  }
  if (width > kMaxCompositeWidth) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a composite of these members would take images of ", width, " pixels; at most ",
        kMaxCompositeWidth, " are supported"));
  }
  if (dim > std::numeric_limits<int>::max()) {
    return absl::InvalidArgumentError(absl::StrCat("a composite of ", dim, " dimensions"));
  }
  layout.width = static_cast<int>(width);
  layout.dim = static_cast<int>(dim);
  for (size_t k = 0; k < members.size(); ++k) {
    CompositeMemberView& view = layout.members[k];
    const int margin = layout.width - view.width * view.factor;
    if (margin % 2 != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          Describe(members, k), ": its field of ", view.width * view.factor,
          " pixels cannot be centred in the composite's ", layout.width));
    }
    view.offset = margin / 2;
  }
  return layout;
}

std::string CompositeModelId(const std::vector<ModelInfo>& members) {
  uint64_t h = kFnv1aBasis;
  auto mix = [&h](const std::string& s) {
    h = Fnv1a(s.data(), s.size(), h);
    const unsigned char separator = 0xff;  // ids "ab"+"c" differ from "a"+"bc"
    h = Fnv1a(&separator, 1, h);
  };
  mix("composite");
  for (size_t k = 0; k < members.size(); ++k) {
    const ModelInfo& m = members[k];
    mix(m.model_id);
    // A native member's id covers its input already; a TorchScript member's is its
    // exporter's and may name weights alone. Where a member's id repeats an earlier
    // member's, its input (pixel size and width) is what tells the two composites apart.
    const bool repeats = std::any_of(members.begin(), members.begin() + k,
                                     [&](const ModelInfo& e) { return e.model_id == m.model_id; });
    if (repeats) mix(absl::StrFormat("%.17g m/px, %d px", m.metres_per_pixel, m.width));
  }
  return absl::StrFormat("%016x", h);
}

void MemberImages(const float* images, int n, int width, const CompositeMemberView& view,
                  float* out) {
  const int f = view.factor;
  const float inv = 1.0f / static_cast<float>(f * f);
  const size_t in_pixels = static_cast<size_t>(width) * width;
  const size_t out_pixels = static_cast<size_t>(view.width) * view.width;
  for (int i = 0; i < n; ++i) {
    const float* image = images + i * in_pixels;
    float* member = out + i * out_pixels;
    for (int r = 0; r < view.width; ++r) {
      for (int c = 0; c < view.width; ++c) {
        float sum = 0;
        for (int dr = 0; dr < f; ++dr) {
          const float* row = image + static_cast<size_t>(view.offset + r * f + dr) * width +
                             view.offset + c * f;
          for (int dc = 0; dc < f; ++dc) sum += row[dc];
        }
        member[static_cast<size_t>(r) * view.width + c] = sum * inv;
      }
    }
  }
}

absl::StatusOr<std::unique_ptr<Embedder>> LoadCompositeEmbedder(const std::string& dir,
                                                                const ModelManifest& manifest,
                                                                const RuntimeOptions& options) {
  std::vector<std::unique_ptr<Embedder>> members;
  std::vector<ModelInfo> infos;
  for (const std::string& name : manifest.members) {
    const std::string member_dir = dir + "/" + name;
    auto member = LoadEmbedder(member_dir, options);
    if (!member.ok()) return member.status();
    if ((*member)->info().backbone == "composite") {
      return absl::InvalidArgumentError(absl::StrCat(
          member_dir, ": a composite's member must be a single network, got a composite"));
    }
    infos.push_back((*member)->info());
    members.push_back(*std::move(member));
  }
  const std::string where = absl::StrCat(dir, "/", kManifestFile, ": ");
  auto layout = PlanComposite(infos);
  if (!layout.ok()) {
    return absl::Status(layout.status().code(), where + std::string(layout.status().message()));
  }
  const ModelInfo& said = manifest.info;
  const ModelInfo made = CompositeInfo(said, infos, *layout);
  auto disagree = [&where](const char* field, const auto& got, const auto& want) {
    return absl::InvalidArgumentError(absl::StrCat(where, field, ": the members make ", want,
                                                   ", the composite says ", got));
  };
  if (said.width != made.width) return disagree("width", said.width, made.width);
  if (said.dim != made.dim) return disagree("dim", said.dim, made.dim);
  if (std::abs(said.metres_per_pixel - made.metres_per_pixel) > 1e-9) {
    return disagree("metres_per_pixel", said.metres_per_pixel, made.metres_per_pixel);
  }
  if (said.model_id != made.model_id) return disagree("model_id", said.model_id, made.model_id);
  if (auto s = ValidateQuerySearch(made); !s.ok()) {
    return absl::InvalidArgumentError(where + std::string(s.message()));
  }
  if (auto s = ValidateFamilies(made, infos); !s.ok()) {
    return absl::InvalidArgumentError(where + std::string(s.message()));
  }
  return std::unique_ptr<Embedder>(
      new CompositeEmbedder(made, *std::move(layout), std::move(members)));
}

absl::StatusOr<ModelManifest> WriteCompositeModel(const std::vector<std::string>& member_dirs,
                                                  const std::string& out_dir,
                                                  const ComposeOptions& options) {
  // Everything that can be checked is checked before anything is written. Every file
  // system call goes through the Env seam (lib/common/env.h).
  Env* env = Env::Default();
  std::vector<ModelManifest> manifests;
  std::vector<ModelInfo> infos;
  std::string members_named;  // "1 = DIR, 2 = DIR" for layout errors, which name indices
  for (size_t k = 0; k < member_dirs.size(); ++k) {
    const std::string& d = member_dirs[k];
    auto m = ReadManifest(d);
    if (!m.ok()) return m.status();
    if (m->runtime == "composite") {
      return absl::InvalidArgumentError(
          absl::StrCat(d, ": a composite's member must be a single network, got a composite"));
    }
    for (const std::string& file : {m->weights_file, m->torchscript_file}) {
      const std::string path = (fs::path(d) / file).string();
      if (!file.empty() && !env->IsFile(path)) {
        return absl::NotFoundError(absl::StrCat(path, ": missing"));
      }
    }
    absl::StrAppend(&members_named, k ? ", " : "", k + 1, " = ", d);
    infos.push_back(m->info);
    manifests.push_back(*std::move(m));
  }
  auto layout = PlanComposite(infos);
  if (!layout.ok()) {
    return absl::Status(layout.status().code(), absl::StrCat(layout.status().message(),
                                                             " (members: ", members_named, ")"));
  }

  ModelManifest out;
  out.runtime = "composite";
  out.weights_file.clear();
  out.info = CompositeInfo(infos[0], infos, *layout);
  if (options.query_headings) out.info.query_headings = *options.query_headings;
  if (options.query_lateral_m) out.info.query_lateral_m = *options.query_lateral_m;
  if (options.families) out.info.families = *options.families;
  if (auto s = ValidateQuerySearch(out.info); !s.ok()) return s;
  if (auto s = ValidateFamilies(out.info, infos); !s.ok()) return s;

  if (env->IsDirectory(out_dir)) {
    auto entries = env->ListDir(out_dir);
    if (!entries.ok()) return entries.status();
    if (!entries->empty()) {
      return absl::AlreadyExistsError(absl::StrCat(
          out_dir, ": exists and is not empty; a composite is written to a new folder"));
    }
  } else if (env->IsFile(out_dir)) {
    return absl::AlreadyExistsError(
        absl::StrCat(out_dir, ": is a file; a composite is written to a new folder"));
  }
  // Built beside its destination and renamed into place once it loads and embeds, so a
  // failure at any step leaves no folder that looks like a model. Each file is synced
  // before the rename.
  const std::string staging = out_dir + ".partial";
  if (auto s = env->RemoveAll(staging); !s.ok()) return s;
  auto fail = [env, &staging](absl::Status s) {
    env->RemoveAll(staging).IgnoreError();
    return s;
  };
  nlohmann::json record = nlohmann::json::array();
  for (size_t k = 0; k < member_dirs.size(); ++k) {
    const std::string name = MemberName(k);
    const std::string target = (fs::path(staging) / name).string();
    if (auto s = env->CreateDirs(target); !s.ok()) return fail(s);
    // The manifest, the network file it names and the training record; not checkpoints.
    const ModelManifest& m = manifests[k];
    std::vector<std::string> files = {kManifestFile, "train_log.csv", "loss_curve.png"};
    for (const std::string& file : {m.weights_file, m.torchscript_file}) {
      if (!file.empty()) files.push_back(file);
    }
    for (const std::string& file : files) {
      const std::string source = (fs::path(member_dirs[k]) / file).string();
      if (!env->IsFile(source)) continue;  // the optional training record
      std::string bytes;
      if (auto s = env->ReadFile(source, &bytes); !s.ok()) return fail(s);
      if (auto s = env->WriteFile(target + "/" + file, bytes, /*sync=*/true); !s.ok()) {
        return fail(s);
      }
    }
    if (auto s = env->SyncPath(target); !s.ok()) return fail(s);
    out.members.push_back(name);
    record.push_back({{"folder", name},
                      {"source", member_dirs[k]},
                      {"model_id", infos[k].model_id},
                      {"width", infos[k].width},
                      {"metres_per_pixel", infos[k].metres_per_pixel},
                      {"dim", infos[k].dim}});
  }
  out.training_json = nlohmann::json({{"composed_from", record}}).dump();
  if (auto s = WriteManifest(staging, out); !s.ok()) return fail(s);
  if (options.check) {
    // Load every member's network and embed one blank image: a member whose network
    // does not give the dimensions its manifest says is found now, not on first use.
    RuntimeOptions rt;
    rt.threads = 1;
    auto loaded = LoadEmbedder(staging, rt);
    if (!loaded.ok()) return fail(loaded.status());
    const std::vector<float> blank(static_cast<size_t>(layout->width) * layout->width, 0.f);
    EmbedOptions embed;
    embed.samples = out.info.families == "closed_form" ? 0 : 2;  // the default's kind, cheaply
    auto families = (*loaded)->Embed(blank.data(), 1, embed);
    if (!families.ok()) return fail(families.status());
  }
  if (auto s = env->Rename(staging, out_dir); !s.ok()) return fail(s);
  const std::string parent = fs::path(out_dir).parent_path().string();
  if (auto s = env->SyncPath(parent.empty() ? "." : parent); !s.ok()) return s;
  return out;
}

}  // namespace radarplace::model
