// Radar odometry for a stream whose vehicle sends none: each scan is decoded to the
// model's Cartesian image once more (the embedding service keeps no state between
// calls) and registered against the stream's previous scan (lib/radar/scan_odometry.h).
//
// The previous image is kept as 8-bit intensities (width² bytes: 16 KiB at the shipped
// model's 128 px), the only per-stream cost beyond the estimate itself. A scan that
// cannot be decoded, a change of image geometry or a correlation too flat to trust
// gives no estimate; the filter then moves by its speed model, as for any stream
// without odometry. Odometry errors never fail a stream: the scan itself was already
// validated by the embedding service.
//
// ScanDecoders is thread-safe and shared by every stream of a server (conversion
// tables are worth caching); StreamOdometry is thread-compatible, one per stream.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "lib/radar/scan_odometry.h"
#include "radarplace/v1/scan.pb.h"
#include "server/scan_decoder.h"

namespace radarplace::server {

class ScanDecoders {
 public:
  // The decoder for images of `width` at `metres_per_pixel`, built on first use.
  const ScanDecoder& For(int width, double metres_per_pixel);

 private:
  std::mutex mu_;
  std::map<std::pair<int, double>, std::unique_ptr<ScanDecoder>> decoders_;
};

class StreamOdometry {
 public:
  explicit StreamOdometry(ScanDecoders* decoders) : decoders_(decoders) {}

  // The model's image geometry scans are decoded at (0: unknown, no estimates). A
  // change forgets the previous scan.
  void SetGeometry(int width, double metres_per_pixel);
  bool has_geometry() const { return width_ >= 8 && metres_per_pixel_ > 0; }

  // The motion from the previous scan given to Next to `scan`; nullopt for the first
  // scan, without a geometry, or when the estimate is not trusted.
  std::optional<radar::ScanMotion> Next(const v1::Scan& scan);

  size_t MemoryBytes() const { return previous_.capacity(); }

 private:
  ScanDecoders* decoders_;
  std::vector<uint8_t> previous_;
  int width_ = 0;
  double metres_per_pixel_ = 0;
};

}  // namespace radarplace::server
