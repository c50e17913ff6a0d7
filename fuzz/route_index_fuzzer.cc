// Any bytes as a route's index.bin: deserialised, and when accepted, searched by KL and
// cosine. Must never crash, and every distance of an accepted index must be finite
// (family_bounds.h).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "lib/place/route_index.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using radarplace::place::RouteIndex;
  auto index = RouteIndex::Deserialize(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!index.ok() || index->size() == 0 || index->dim() > 4096) return 0;
  const int d = index->dim();
  std::vector<float> mean(d, 0.0f), variance(d, 1e-3f);
  mean[0] = 1.0f;
  for (auto rerank : {radarplace::place::Rerank::kKl, radarplace::place::Rerank::kCosine}) {
    radarplace::place::SearchOptions options;
    options.top_k = 3;
    options.num_candidates = 8;
    options.rerank = rerank;
    auto found = index->Search(mean.data(), variance.data(), options);
    if (!found.ok()) std::abort();  // a valid query on an accepted index must search
    for (const auto& c : *found) {
      if (!std::isfinite(c.kl) || !std::isfinite(c.cosine_distance)) std::abort();
    }
  }
  return 0;
}
