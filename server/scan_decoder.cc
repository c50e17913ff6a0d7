#include "server/scan_decoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace radarplace::server {

namespace {

constexpr double kTwoPi = 6.283185307179586;

absl::Status Bad(const std::string& field, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ".", what));
}

}  // namespace

ScanDecoder::ScanDecoder(int width, double metres_per_pixel, size_t max_cached_tables)
    : tables_(radar::CartesianGeometry{width, metres_per_pixel}, max_cached_tables) {}

int ScanDecoder::BinsNeeded(double range_resolution_m) const {
  return tables_.geometry().BinsNeeded(range_resolution_m);
}

int64_t ScanDecoder::Timestamp(const v1::Scan& scan) {
  if (scan.has_polar()) return scan.polar().timestamp_us();
  if (scan.has_cartesian()) return scan.cartesian().timestamp_us();
  return 0;
}

size_t ScanDecoder::cached_tables() const { return tables_.tables_cached(); }

absl::Status ScanDecoder::Decode(const v1::Scan& scan, const std::string& field,
                                 float* out) const {
  switch (scan.input_case()) {
    case v1::Scan::kPolar: return DecodePolar(scan.polar(), field + ".polar", out);
    case v1::Scan::kCartesian: return DecodeCartesian(scan.cartesian(), field + ".cartesian", out);
    default:
      return absl::InvalidArgumentError(absl::StrCat(field, ": empty scan (set polar or cartesian)"));
  }
}

absl::Status ScanDecoder::DecodePolar(const v1::PolarScan& scan, const std::string& field,
                                      float* out) const {
  const int64_t a = scan.num_azimuths();
  const int64_t b = scan.num_bins();
  if (a < 2 || a > kMaxAzimuths) {
    return Bad(field, absl::StrCat("num_azimuths: expected 2..", kMaxAzimuths, ", got ", a));
  }
  if (b < 1 || b > kMaxBins) {
    return Bad(field, absl::StrCat("num_bins: expected 1..", kMaxBins, ", got ", b));
  }
  const double res = scan.range_resolution_m();
  if (!(res >= kMinRangeResolutionM && res <= kMaxRangeResolutionM)) {
    return Bad(field, absl::StrCat("range_resolution_m: expected [", kMinRangeResolutionM, ", ",
                                   kMaxRangeResolutionM, "] metres per bin, got ", res));
  }
  if (scan.power().empty()) return Bad(field, "power: empty");
  if (static_cast<int64_t>(scan.power().size()) != a * b) {
    return Bad(field, absl::StrCat("power: expected num_azimuths*num_bins = ", a, "*", b, " = ",
                                   a * b, " bytes, got ", scan.power().size()));
  }
  double first = 0.0;
  double step = kTwoPi / static_cast<double>(a);
  if (scan.azimuths_rad_size() != 0) {
    if (scan.azimuths_rad_size() != a) {
      return Bad(field, absl::StrCat("azimuths_rad: expected ", a, " angles (or none), got ",
                                     scan.azimuths_rad_size()));
    }
    for (int i = 0; i < a; ++i) {
      double angle = scan.azimuths_rad(i);
      if (!std::isfinite(angle) || angle < 0 || angle >= kTwoPi + 1e-9) {
        return Bad(field, absl::StrCat("azimuths_rad[", i, "]: expected [0, 2*pi), got ", angle));
      }
      if (i > 0 && angle <= scan.azimuths_rad(i - 1)) {
        return Bad(field, absl::StrCat("azimuths_rad[", i, "]: not increasing (", angle,
                                       " after ", scan.azimuths_rad(i - 1), ")"));
      }
    }
    first = scan.azimuths_rad(0);
    step = scan.azimuths_rad(1) - scan.azimuths_rad(0);  // the SDK takes Δθ from rows 0 and 1
    const double mean_step = (scan.azimuths_rad(a - 1) - first) / static_cast<double>(a - 1);
    for (int i = 1; i < a; ++i) {
      const double d = scan.azimuths_rad(i) - scan.azimuths_rad(i - 1);
      if (std::fabs(d - mean_step) > kAzimuthSpacingTolerance * mean_step) {
        return Bad(field, absl::StrCat("azimuths_rad[", i, "]: not evenly spaced (step ", d,
                                       " rad, the scan's mean step is ", mean_step,
                                       " rad; tolerance ", kAzimuthSpacingTolerance * 100, " %)"));
      }
    }
  }
  if (scan.azimuth_timestamps_us_size() != 0 && scan.azimuth_timestamps_us_size() != a) {
    return Bad(field, absl::StrCat("azimuth_timestamps_us: expected ", a, " (or none), got ",
                                   scan.azimuth_timestamps_us_size()));
  }
  if (!scan.valid().empty() && static_cast<int64_t>(scan.valid().size()) != a) {
    return Bad(field,
               absl::StrCat("valid: expected ", a, " bytes (or none), got ", scan.valid().size()));
  }
  // Rows flagged invalid hold the sensor's interpolation and are converted as recorded,
  // as offline tools and the client's own conversion read them; a scan of nothing but
  // interpolation has no reading in it.
  if (!scan.valid().empty() &&
      std::count(scan.valid().begin(), scan.valid().end(), '\0') == a) {
    return Bad(field, "valid: every azimuth row is flagged invalid");
  }
  const uint8_t* power = reinterpret_cast<const uint8_t*>(scan.power().data());
  const radar::PolarLayout layout{static_cast<int>(a), static_cast<int>(b), res, first, step};
  tables_.Tables(layout)->Convert(power, static_cast<int>(b), out);
  return absl::OkStatus();
}

absl::Status ScanDecoder::DecodeCartesian(const v1::CartesianImage& image,
                                          const std::string& field, float* out) const {
  const int w = width();
  if (static_cast<int>(image.width()) != w) {
    return Bad(field, absl::StrCat("width: the model takes ", w, " pixels, got ", image.width()));
  }
  if (!(std::fabs(image.metres_per_pixel() - metres_per_pixel()) <= 1e-6)) {
    return Bad(field, absl::StrCat("metres_per_pixel: the model takes ",
                                   metres_per_pixel(), ", got ", image.metres_per_pixel()));
  }
  const size_t pixels = static_cast<size_t>(w) * w;
  const std::string& data = image.pixels();
  switch (image.encoding()) {
    case v1::PIXEL_ENCODING_UNSPECIFIED:
    case v1::PIXEL_ENCODING_UINT8: {
      if (data.size() != pixels) {
        return Bad(field, absl::StrCat("pixels: expected ", pixels, " uint8 bytes, got ", data.size()));
      }
      for (size_t i = 0; i < pixels; ++i) out[i] = static_cast<uint8_t>(data[i]) / 255.0f;
      return absl::OkStatus();
    }
    case v1::PIXEL_ENCODING_FLOAT32: {
      if (data.size() != pixels * 4) {
        return Bad(field, absl::StrCat("pixels: expected ", pixels * 4, " bytes (float32), got ",
                                       data.size()));
      }
      std::memcpy(out, data.data(), pixels * 4);  // little-endian hosts only (x86, arm64)
      for (size_t i = 0; i < pixels; ++i) {
        if (!std::isfinite(out[i]) || out[i] < 0.0f || out[i] > 1.0f) {
          return Bad(field, absl::StrCat("pixels[", i, "]: expected a float in [0, 1], got ", out[i]));
        }
      }
      return absl::OkStatus();
    }
    default:
      return Bad(field, absl::StrCat("encoding: unknown value ", static_cast<int>(image.encoding())));
  }
}

}  // namespace radarplace::server
