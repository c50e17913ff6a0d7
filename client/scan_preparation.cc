#include "client/scan_preparation.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "lib/baseline/scan_context.h"
#include "lib/radar/cartesian.h"

namespace radarplace::client {

absl::StatusOr<Preparation> ParsePreparation(const std::string& name) {
  if (name == "polar") return Preparation::kPolar;
  if (name == "crop") return Preparation::kCropped;
  if (name == "cartesian") return Preparation::kCartesian;
  return absl::InvalidArgumentError(
      absl::StrCat("--prepare: expected polar, crop or cartesian, got '", name, "'"));
}

const char* PreparationName(Preparation preparation) {
  switch (preparation) {
    case Preparation::kPolar: return "polar";
    case Preparation::kCropped: return "crop";
    case Preparation::kCartesian: return "cartesian";
  }
  return "?";
}

v1::PolarScan ToWirePolar(const radar::PolarScan& scan, int max_bins) {
  const int a_count = scan.num_azimuths();
  const int bins = max_bins > 0 ? std::min(max_bins, scan.num_bins) : scan.num_bins;
  v1::PolarScan out;
  out.set_timestamp_us(scan.timestamp_us);
  out.set_num_azimuths(a_count);
  out.set_num_bins(bins);
  out.set_range_resolution_m(scan.range_resolution_m);
  std::string* power = out.mutable_power();
  power->resize(static_cast<size_t>(a_count) * bins);
  for (int a = 0; a < a_count; ++a) {
    std::copy(scan.row(a), scan.row(a) + bins, power->begin() + static_cast<size_t>(a) * bins);
  }
  out.mutable_azimuths_rad()->Add(scan.azimuths_rad.begin(), scan.azimuths_rad.end());
  out.mutable_azimuth_timestamps_us()->Add(scan.azimuth_timestamps_us.begin(),
                                           scan.azimuth_timestamps_us.end());
  out.set_valid(std::string(scan.valid.begin(), scan.valid.end()));
  return out;
}

ScanPreparer::ScanPreparer(Preparation preparation, v1::ModelInfo model, bool scan_context)
    : preparation_(preparation),
      model_(std::move(model)),
      scan_context_(scan_context),
      tables_(radar::CartesianGeometry{static_cast<int>(model_.width()), model_.metres_per_pixel()},
              /*max_tables=*/4) {}

ScanPreparer::~ScanPreparer() = default;

int ScanPreparer::BinsToSend(const radar::PolarScan& scan) const {
  if (preparation_ == Preparation::kPolar) return scan.num_bins;
  // bins_needed_oxford is for 0.0432 m bins; other sensors need the same range.
  radar::CartesianGeometry geometry;
  geometry.width = static_cast<int>(model_.width());
  geometry.metres_per_pixel = model_.metres_per_pixel();
  int needed = geometry.BinsNeeded(scan.range_resolution_m);
  if (std::abs(scan.range_resolution_m - radar::kOxfordRangeResolutionM) < 1e-9 &&
      model_.bins_needed_oxford() > 0) {
    needed = std::max<int>(needed, model_.bins_needed_oxford());
  }
  return std::min(needed, scan.num_bins);
}

absl::StatusOr<v1::Scan> ScanPreparer::Prepare(const radar::PolarScan& scan) const {
  if (absl::Status valid = scan.Validate(); !valid.ok()) return valid;
  v1::Scan out;
  switch (preparation_) {
    case Preparation::kPolar:
      *out.mutable_polar() = ToWirePolar(scan);
      return out;
    case Preparation::kCropped:
      *out.mutable_polar() = ToWirePolar(scan, BinsToSend(scan));
      return out;
    case Preparation::kCartesian: {
      if (model_.width() == 0 || model_.metres_per_pixel() <= 0) {
        return absl::FailedPreconditionError(
            "cartesian preparation needs the model's geometry (GetModelInfo returned width 0)");
      }
      const int w = static_cast<int>(model_.width());
      std::vector<float> image(static_cast<size_t>(w) * w);
      tables_.Tables(scan)->Convert(scan.power.data(), scan.num_bins, image.data());
      v1::CartesianImage* cart = out.mutable_cartesian();
      cart->set_timestamp_us(scan.timestamp_us);
      cart->set_width(w);
      cart->set_metres_per_pixel(model_.metres_per_pixel());
      cart->set_encoding(v1::PIXEL_ENCODING_UINT8);
      std::string* pixels = cart->mutable_pixels();
      pixels->resize(image.size());
      for (size_t i = 0; i < image.size(); ++i) {
        const float v = std::clamp(image[i], 0.0f, 1.0f);
        (*pixels)[i] = static_cast<char>(static_cast<uint8_t>(std::lround(v * 255.0f)));
      }
      // The polar scan's Scan Context, which the image no longer holds, for the map
      // service's re-ranking; a scan too coarse for it goes without.
      if (!scan_context_) return out;
      const baseline::ScanContextOptions sc_options =
          baseline::ServiceScanContextOptions(w, model_.metres_per_pixel());
      auto sc = baseline::MakeScanContext(
          baseline::PolarPower{scan.power.data(), scan.num_azimuths(), scan.num_bins,
                               scan.range_resolution_m},
          sc_options);
      if (sc.ok()) {
        v1::ScanContextDescriptor* d = cart->mutable_scan_context();
        d->set_rings(static_cast<uint32_t>(sc_options.rings));
        d->set_sectors(static_cast<uint32_t>(sc_options.sectors));
        d->set_max_range_m(sc_options.max_range_m);
        d->set_cells(baseline::ScanContextCellBytes(*sc));
      }
      return out;
    }
  }
  return absl::InternalError("unknown preparation");
}

}  // namespace radarplace::client
