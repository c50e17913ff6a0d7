// Any bytes as a route's CURRENT and as a version's manifest.json, parsed as the route
// store's loader parses them (server/route_files.h). Must never crash; an accepted
// manifest must belong to the route it was read for, and its checksum check must
// answer for any index bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "server/route_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace radarplace::server;
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto current = ParseCurrent(bytes, "routes/r/CURRENT");
  if (current.ok() && (current->size() < 9 || (*current)[0] != 'v')) std::abort();
  auto manifest = ParseManifest(bytes, "r", "routes/r/v00000001/manifest.json");
  if (manifest.ok()) {
    if (manifest->route_id() != "r") std::abort();
    (void)CheckIndexChecksum(*manifest, bytes, "routes/r/v00000001/index.bin");
  }
  return 0;
}
