// The embedding network as the rest of the system sees it: Cartesian radar images in,
// MC-dropout embedding families out. This header is deliberately free of libtorch so
// that servers, evaluation and tools can use a model without compiling torch headers;
// the implementation lives beside it in lib/model.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::model {

// What a trained model is and what input it takes (also written as model.json).
struct ModelInfo {
  std::string model_id;          // hash of the weights and network fields; embeddings carry it
  std::string backbone;          // "vgg19", "resnet152", "lite" or "ring"
  int width = 128;               // W: Cartesian input is W×W
  double metres_per_pixel = 1.0;
  int dim = 0;                   // d: embedding length
  // T for families when the caller passes 0. Dropout sits in the head only, so T costs
  // next to nothing beside the trunk (an evaluation took the same time at 24 and 48), and
  // more samples make the variances KL divides by less noisy: on a validation city KL's
  // R@P95 went 0.121 → 0.140 → 0.144 at T = 24, 48, 96 (cosine 0.138).
  int default_samples = 48;
  double dropout = 0.5;          // p of the head's dropout layers
  std::string head = "classifier";  // "classifier" or "projection" (NetworkConfig::head)
  std::string strategy;          // batch strategy it was trained with
  // Headings a query scan is searched at (1, 2 or 4 quarter-turn steps: 1 = as driven,
  // 2 = also turned 180°, 4 = every quarter turn). A model whose embedding is not
  // heading-invariant recognises a road driven the other way only when its queries are
  // also tried turned; the map service and `radarplace eval` read this default.
  int query_headings = 1;
  // Lateral search: each heading of a query is also tried as seen from this many metres
  // to its right and to its left (a lane's width), so a road driven in another lane than
  // the teach run still matches; 0 = off. Costs 3× the query's embedding work. Valid
  // values: lib/common/lateral_pixels.h.
  double query_lateral_m = 0;
  // How a request for the default families (samples 0) is answered: "sampled" (T =
  // default_samples dropout passes) or "closed_form" (the variances that infinitely many
  // passes would estimate, computed exactly; needs a native projection-head network or a
  // composite of them). A request for T > 0 samples is sampled either way.
  std::string families = "sampled";
};

// Whether `f` is a valid ModelInfo::families.
inline bool ValidFamilies(const std::string& f) { return f == "sampled" || f == "closed_form"; }

// Whether `h` is a valid ModelInfo::query_headings.
inline bool ValidQueryHeadings(int h) { return h == 1 || h == 2 || h == 4; }

// A scan's family: T embeddings with dropout active, as per-dimension mean and
// variance, and the deterministic (dropout off) embedding. All L2-normalised before
// the statistics are taken. mean/variance are empty when only deterministic was asked.
// A closed-form family has samples 0, mean = deterministic and the exact variances.
struct EmbeddingFamily {
  std::vector<float> mean;
  std::vector<float> variance;
  std::vector<float> deterministic;
  int samples = 0;
};

struct EmbedOptions {
  int samples = 0;               // T; 0 = the model's default (ModelInfo::families)
  bool deterministic_only = false;
  // Closed-form families whatever the model's default; samples must then be 0. An
  // error for networks without a projection head.
  bool closed_form = false;
  // Dropout masks. 0: each image's masks derive from a hash of its pixels and of the
  // model's weights (a TorchScript model's: its id), so a scan's family is a function of
  // the scan (the same answer on every call, server and restart, whatever else shares its
  // batch). Non-zero: drawn from this seed for the whole call (reproducible for the same
  // batch).
  uint64_t seed = 0;
};

// Whether a call with `options` gets closed-form families from a model described by
// `info`: asked for, or the model's default when no T is given (never for
// deterministic_only). An error when closed_form is asked for with samples > 0.
absl::StatusOr<bool> UsesClosedForm(const ModelInfo& info, const EmbedOptions& options);

struct RuntimeOptions {
  std::string device = "cpu";    // "cpu" or "cuda" (when libtorch was built with it)
  int threads = 0;               // intra-op threads; 0 = all cores of this machine
};

// Thread-safe: Embed may be called concurrently from several threads.
class Embedder {
 public:
  virtual ~Embedder() = default;
  virtual const ModelInfo& info() const = 0;
  // `images` holds n × W × W floats in [0, 1], row-major, W = info().width.
  // Returns n families in order. The trunk runs once per image; the head T times
  // (sampled) or once (closed form).
  virtual absl::StatusOr<std::vector<EmbeddingFamily>> Embed(const float* images, int n,
                                                             const EmbedOptions& options) = 0;
};

// Loads a model folder written by `radarplace train` (or a Python TorchScript export
// following docs/model-format.md). Errors name the file and what is wrong.
absl::StatusOr<std::unique_ptr<Embedder>> LoadEmbedder(const std::string& model_dir,
                                                       const RuntimeOptions& options = {});

}  // namespace radarplace::model
