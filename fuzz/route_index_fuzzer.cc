// Any bytes as a route's index.bin: deserialised, and when accepted, searched by KL and
// cosine. Must never crash, and every distance of an accepted index must be finite
// (family_bounds.h). Each input is tried twice: as given, and with its trailing
// checksum rewritten to match, so mutations reach the parsers behind the checksum
// (projection, compact codes, HNSW graph, IVF cells) instead of stopping at it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include <string>

#include "lib/place/byte_image.h"
#include "lib/place/route_index.h"

namespace {

void TryImage(std::string_view bytes) {
  using radarplace::place::RouteIndex;
  auto index = RouteIndex::Deserialize(bytes);
  if (!index.ok() || index->size() == 0 || index->dim() > 4096) return;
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
  std::vector<float> self;
  if (!index->PlaceDistances(0, {0}, radarplace::place::Rerank::kKl, &self).ok()) std::abort();
  if (!std::isfinite(self[0])) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  TryImage(bytes);
  if (size > 16) {
    std::string fixed(bytes.substr(0, size - 8));
    const uint64_t sum = radarplace::place::Fnv1a64(fixed.data(), fixed.size());
    fixed.append(reinterpret_cast<const char*>(&sum), 8);
    TryImage(fixed);
  }
  return 0;
}
