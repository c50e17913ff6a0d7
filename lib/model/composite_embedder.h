// A composite model: several trained networks that look at one scan at different scales
// (e.g. 128 pixels of 1 m for fine detail and 128 pixels of 2 m for the wider layout),
// served as one model. Its input is one Cartesian image at the finest member's pixel
// size, wide enough for every member; each member sees the centre of that image
// averaged down to its own pixel size. Its family joins the members' families
// dimension by dimension, each member's part scaled by 1/√M (M members) so that the
// joined sample vectors stay unit-length.
//
// Why joining is the right distance: a joined family is the product of the members'
// independent diagonal Gaussians, so KL(query ‖ place) of the composite is exactly the
// sum of the members' KLs, and cosine distance is the mean of the members' cosine
// distances. Every service, index and evaluation then ranks by both scales without
// knowing that there are two networks: to them it is one model of width W and
// dimension Σ d.
//
// On disk (docs/model-format.md): model.json with runtime "composite" and "members"
// naming sub-folders, each a model folder of its own. Torch-free: members are loaded
// through LoadEmbedder. Thread-safe like its members.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/model/embedder.h"
#include "lib/model/model_manifest.h"

namespace radarplace::model {

// The widest composite image, in pixels: a larger one is refused (its Cartesian tables
// alone would take gigabytes in a server).
inline constexpr int kMaxCompositeWidth = 4096;

// Where one member's input lies in the composite image.
struct CompositeMemberView {
  int factor = 1;   // composite pixels per member pixel, along each axis
  int offset = 0;   // first composite row and column of the member's field
  int width = 0;    // the member's W
  int dim = 0;      // the member's d
};

struct CompositeLayout {
  int width = 0;                 // the composite's W: the widest member field
  double metres_per_pixel = 0;   // the finest member's pixel size
  int dim = 0;                   // Σ members' d
  std::vector<CompositeMemberView> members;
};

// The layout of a composite of `members` (in order). Errors name the member (by its
// index and model id): fewer than 2, the same model twice on the same input, a pixel
// size that is not a whole multiple of the finest one, a field that cannot be centred on
// the composite's pixels, or an image wider than kMaxCompositeWidth.
absl::StatusOr<CompositeLayout> PlanComposite(const std::vector<ModelInfo>& members);

// The model id of a composite: a hash of its members' ids in order, and of the input
// (pixel size, width) of any member whose id repeats an earlier member's.
std::string CompositeModelId(const std::vector<ModelInfo>& members);

// Writes member `view`'s images (n × view.width² floats) from n composite images of
// `width`² floats: the centre field averaged over factor × factor blocks.
void MemberImages(const float* images, int n, int width, const CompositeMemberView& view,
                  float* out);

// Loads the composite model folder `dir` whose manifest is `manifest` (runtime
// "composite"): every member through LoadEmbedder, then the layout. Errors name the
// folder: a member that is itself composite, a layout error (as PlanComposite), or a
// width, pixel size, dim or model id in model.json that the members do not make
// (expected vs got), or a query search the composite's pixels cannot render.
absl::StatusOr<std::unique_ptr<Embedder>> LoadCompositeEmbedder(const std::string& dir,
                                                                const ModelManifest& manifest,
                                                                const RuntimeOptions& options);

struct ComposeOptions {
  // The composite's query search; unset: the first member's.
  std::optional<int> query_headings;
  std::optional<double> query_lateral_m;
  // The composite's default families (ModelInfo::families); unset: the first member's.
  std::optional<std::string> families;
  // Load the composite and embed one image before it is moved into place.
  bool check = true;
};

// Makes the composite folder `out_dir` (which must not exist, or be empty) from the
// model folders `member_dirs`: each member's manifest, network file and training record
// are copied into member-<k> (k from 1) of out_dir + ".partial", model.json is written,
// the result is checked (ComposeOptions::check) and then renamed to out_dir. A failure
// at any step removes the partial folder, so nothing half-made looks like a model.
// Returns the manifest written. Errors name the folder or field at fault.
absl::StatusOr<ModelManifest> WriteCompositeModel(const std::vector<std::string>& member_dirs,
                                                  const std::string& out_dir,
                                                  const ComposeOptions& options = {});

}  // namespace radarplace::model
