#include "client/scan_preparation.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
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

ScanPreparer::ScanPreparer(Preparation preparation, v1::ModelInfo model)
    : preparation_(preparation), model_(std::move(model)) {}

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

std::shared_ptr<const radar::PolarToCartesian> ScanPreparer::ConverterFor(
    const radar::PolarScan& scan) const {
  // Same parameters the SDK (and the server) take from the scan itself.
  const int a_count = scan.num_azimuths();
  const double first = scan.azimuths_rad.empty() ? 0.0 : scan.azimuths_rad[0];
  const double step = a_count >= 2 ? scan.azimuths_rad[1] - scan.azimuths_rad[0] : -1.0;
  radar::CartesianGeometry geometry;
  geometry.width = static_cast<int>(model_.width());
  geometry.metres_per_pixel = model_.metres_per_pixel();
  // Only the bins the image reaches go into the table (as the server builds it), so
  // full and cropped scans of one sensor share a table.
  const int bins_used = std::min(scan.num_bins, geometry.BinsNeeded(scan.range_resolution_m));
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : converters_) {
    if (c.num_azimuths == a_count && c.num_bins == bins_used &&
        c.range_resolution_m == scan.range_resolution_m && c.first_azimuth_rad == first &&
        c.azimuth_step_rad == step) {
      return c.converter;
    }
  }
  auto converter = std::make_shared<const radar::PolarToCartesian>(
      geometry, a_count, bins_used, scan.range_resolution_m, first, step);
  // A handful of sensor geometries at most; keep the newest few.
  if (converters_.size() >= 4) converters_.erase(converters_.begin());
  converters_.push_back({a_count, bins_used, scan.range_resolution_m, first, step, converter});
  return converter;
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
      const auto converter = ConverterFor(scan);
      const int w = static_cast<int>(model_.width());
      std::vector<float> image(static_cast<size_t>(w) * w);
      converter->Convert(scan.power.data(), scan.num_bins, image.data());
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
      return out;
    }
  }
  return absl::InternalError("unknown preparation");
}

}  // namespace radarplace::client
