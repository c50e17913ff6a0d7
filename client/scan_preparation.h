// Turns a radar::PolarScan into the wire Scan a vehicle sends, optionally prepared
// on the vehicle so that far fewer bytes cross the network:
//   kPolar      the whole sweep as recorded (Oxford: 400 × 3768 bins, ~1.5 MB);
//   kCropped    the polar sweep cut to ModelInfo.bins_needed (the bins the model's
//               Cartesian conversion reads; beyond them nothing is sampled);
//   kCartesian  the model's W×W input image, 8-bit (W=128: 16 kB), converted here
//               exactly as the server would (lib/radar PolarToCartesian), with the
//               scan's Scan Context descriptor (4.8 kB) for the map service's
//               re-ranking, which the image alone cannot give.
// kCropped and kCartesian give the same embedding as kPolar up to the uint8
// quantisation of the Cartesian pixels.
//
// Thread-safe: Prepare may be called concurrently (conversion tables are cached in a
// radar::PolarToCartesianCache and shared read-only).
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "lib/radar/cartesian_cache.h"
#include "lib/radar/polar_scan.h"
#include "radarplace/v1/embedding.pb.h"
#include "radarplace/v1/scan.pb.h"

namespace radarplace::client {

enum class Preparation { kPolar, kCropped, kCartesian };
// "polar", "crop", "cartesian".
absl::StatusOr<Preparation> ParsePreparation(const std::string& name);
const char* PreparationName(Preparation preparation);

// The whole scan as a wire PolarScan (no cropping).
v1::PolarScan ToWirePolar(const radar::PolarScan& scan, int max_bins = 0);

class ScanPreparer {
 public:
  // kCropped and kCartesian need the model's geometry (GetModelInfo); kPolar ignores it.
  // `scan_context` false: Cartesian images go without their Scan Context descriptor,
  // 4.8 kB less per scan, for a map service run without re-ranking or a link that
  // cannot spare it (the map service then ranks those queries by the network alone).
  ScanPreparer(Preparation preparation, v1::ModelInfo model, bool scan_context = true);
  ~ScanPreparer();

  Preparation preparation() const { return preparation_; }
  // Bins kept for a scan of `range_resolution_m` under kCropped (all bins for kPolar).
  int BinsToSend(const radar::PolarScan& scan) const;
  absl::StatusOr<v1::Scan> Prepare(const radar::PolarScan& scan) const;

 private:
  Preparation preparation_;
  v1::ModelInfo model_;
  bool scan_context_ = true;
  // A vehicle has one sensor or a few, so a few tables.
  mutable radar::PolarToCartesianCache tables_;
};

}  // namespace radarplace::client
