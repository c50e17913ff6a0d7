#include "lib/radar/cartesian.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_cat.h"

namespace radarplace::radar {
namespace {

// cv::remap quantises float sample coordinates to 1/32 pixel (INTER_BITS = 5) and
// takes its bilinear weights from a table of those fractions; we reproduce that so
// our images equal the SDK's cv2.remap output, not just approximate it.
constexpr int kInterBits = 5;
constexpr int kInterTabSize = 1 << kInterBits;

// p / 255 in float32, as the SDK's `fft_data.astype(np.float32) / 255.`.
struct PowerTable {
  float value[256];
  PowerTable() {
    for (int p = 0; p < 256; ++p) value[p] = static_cast<float>(p) / 255.0f;
  }
};
const PowerTable& Powers() {
  static const PowerTable table;
  return table;
}

// The SDK's np.linspace(-m, m, W, dtype=float32): computed in double, then rounded.
std::vector<float> PixelCoordinates(int width, double half_extent) {
  std::vector<float> coords(width, 0.0f);
  if (width == 1) return coords;
  const double step = 2.0 * half_extent / (width - 1);
  for (int k = 0; k < width; ++k) coords[k] = static_cast<float>(k * step - half_extent);
  coords[width - 1] = static_cast<float>(half_extent);
  return coords;
}

}  // namespace

double CartesianGeometry::HalfExtentM() const {
  if (width % 2 == 0) return (width / 2.0 - 0.5) * metres_per_pixel;
  return (width / 2) * metres_per_pixel;
}

int CartesianGeometry::BinsNeeded(double range_resolution_m) const {
  // In double and clamped, so a resolution far below any sensor's cannot overflow an int.
  const double corner = std::sqrt(2.0) * HalfExtentM();
  const double bins = std::ceil(corner / range_resolution_m) + 1;
  return bins < 1e9 ? static_cast<int>(bins) : 1'000'000'000;
}

PolarToCartesian::PolarToCartesian(const CartesianGeometry& geometry, int num_azimuths,
                                   int num_bins, double range_resolution_m,
                                   double first_azimuth_rad, double azimuth_step_rad)
    : geometry_(geometry), num_azimuths_(num_azimuths), num_bins_(num_bins) {
  const int w = std::max(0, geometry.width);
  const int a_count = num_azimuths;
  // A degenerate layout gets all-zero taps (an all-black image) rather than a crash.
  taps_.assign(static_cast<size_t>(w) * w, Tap{{0, 0}, {0, 0}, {0, 0, 0, 0}});
  if (w == 0 || a_count < 1 || num_bins < 1 || !(range_resolution_m > 0)) return;
  // Not positive (or not a number): the scan carries no usable step; assume 2π/A.
  if (!(azimuth_step_rad > 0)) azimuth_step_rad = 2.0 * M_PI / a_count;
  // Everything below is float32 arithmetic in the SDK's order of operations.
  const float res = static_cast<float>(range_resolution_m);
  const float half_res = res / 2.0f;
  const float theta0 = static_cast<float>(first_azimuth_rad);
  const float step = static_cast<float>(first_azimuth_rad + azimuth_step_rad) - theta0;
  const float two_pi = static_cast<float>(2.0 * M_PI);
  const std::vector<float> coords = PixelCoordinates(w, geometry.HalfExtentM());
  // The SDK pads the scan with its last row before row 0 and its first row after row
  // A-1 (interpolate_crossover), so padded row p is original row (p − 1) mod A.
  const int padded_rows = a_count + 2;
  auto original_row = [a_count](int padded) {
    return padded == 0 ? a_count - 1 : (padded == a_count + 1 ? 0 : padded - 1);
  };
  for (int i = 0; i < w; ++i) {
    const float x = -coords[i];
    for (int j = 0; j < w; ++j) {
      const float y = coords[j];
      const float range = std::sqrt(y * y + x * x);
      float angle = std::atan2(y, x);
      if (angle < 0) angle += two_pi;
      float u = (range - half_res) / res;
      if (u < 0) u = 0;
      float v = (angle - theta0) / step;
      v = v + 1.0f;
      // cv::remap: round to 1/32 pixel, split into integer cell and table fraction.
      const int iu = static_cast<int>(std::lrint(u * kInterTabSize));
      const int iv = static_cast<int>(std::lrint(v * kInterTabSize));
      const int su = iu >> kInterBits, fu = iu & (kInterTabSize - 1);
      const int sv = iv >> kInterBits, fv = iv & (kInterTabSize - 1);
      const float tu1 = fu * (1.0f / kInterTabSize), tu0 = 1.0f - tu1;
      const float tv1 = fv * (1.0f / kInterTabSize), tv0 = 1.0f - tv1;
      const float weights[4] = {tv0 * tu0, tv0 * tu1, tv1 * tu0, tv1 * tu1};
      Tap& tap = taps_[static_cast<size_t>(i) * w + j];
      for (int k = 0; k < 4; ++k) {
        const int pr = sv + k / 2;  // padded row
        const int c = su + k % 2;
        const bool inside = pr >= 0 && pr < padded_rows && c >= 0 && c < num_bins;
        tap.weight[k] = inside ? weights[k] : 0.0f;
        // Outside taps point at a harmless in-range byte; their weight is zero.
        if (k % 2 == 0) tap.row[k / 2] = (pr >= 0 && pr < padded_rows) ? original_row(pr) : 0;
        if (k / 2 == 0) tap.col[k] = (c >= 0 && c < num_bins) ? c : 0;
      }
    }
  }
}

PolarToCartesian PolarToCartesian::ForScan(const CartesianGeometry& geometry,
                                           const PolarScan& scan) {
  if (scan.num_azimuths() < 2) {
    return PolarToCartesian(geometry, scan.num_azimuths(), scan.num_bins,
                            scan.range_resolution_m);
  }
  const double theta0 = static_cast<float>(scan.azimuths_rad[0]);
  const double theta1 = static_cast<float>(scan.azimuths_rad[1]);
  return PolarToCartesian(geometry, scan.num_azimuths(), scan.num_bins, scan.range_resolution_m,
                          theta0, theta1 - theta0);
}

absl::Status PolarToCartesian::CheckCompatible(const PolarScan& scan) const {
  if (scan.num_azimuths() != num_azimuths_) {
    return absl::InvalidArgumentError(
        absl::StrCat("polar->Cartesian tables are for ", num_azimuths_,
                     " azimuths, the scan has ", scan.num_azimuths()));
  }
  if (scan.power.size() != static_cast<size_t>(scan.num_azimuths()) * scan.num_bins) {
    return absl::InvalidArgumentError(absl::StrCat("scan power has ", scan.power.size(),
                                                   " bytes, expected ", scan.num_azimuths(),
                                                   " x ", scan.num_bins));
  }
  return absl::OkStatus();
}

void PolarToCartesian::Convert(const uint8_t* power, int row_stride, float* out) const {
  const float* lut = Powers().value;
  const size_t n = taps_.size();
  for (size_t p = 0; p < n; ++p) {
    const Tap& t = taps_[p];
    const uint8_t* top = power + static_cast<size_t>(t.row[0]) * row_stride;
    const uint8_t* bottom = power + static_cast<size_t>(t.row[1]) * row_stride;
    // Same summation order as cv::remap's bilinear kernel.
    out[p] = lut[top[t.col[0]]] * t.weight[0] + lut[top[t.col[1]]] * t.weight[1] +
             lut[bottom[t.col[0]]] * t.weight[2] + lut[bottom[t.col[1]]] * t.weight[3];
  }
}

void PolarToCartesian::ConvertShortRows(const PolarScan& scan, float* out) const {
  const float* lut = Powers().value;
  const int bins = scan.num_bins;
  const size_t n = taps_.size();
  for (size_t p = 0; p < n; ++p) {
    const Tap& t = taps_[p];
    float sum = 0.0f;
    for (int k = 0; k < 4; ++k) {
      const int c = t.col[k % 2];
      const float value = c < bins ? lut[scan.row(t.row[k / 2])[c]] : 0.0f;
      sum += value * t.weight[k];
    }
    out[p] = sum;
  }
}

void PolarToCartesian::Convert(const PolarScan& scan, float* out) const {
  if (absl::Status ok = CheckCompatible(scan); !ok.ok()) {
    std::fprintf(stderr, "PolarToCartesian::Convert: %s\n", std::string(ok.message()).c_str());
    std::abort();
  }
  if (scan.num_bins >= num_bins_) {
    Convert(scan.power.data(), scan.num_bins, out);
  } else {
    ConvertShortRows(scan, out);
  }
}

std::vector<float> PolarToCartesian::Convert(const PolarScan& scan) const {
  std::vector<float> out(taps_.size());
  Convert(scan, out.data());
  return out;
}

}  // namespace radarplace::radar
