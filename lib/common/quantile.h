// Quantiles of samples, in the two conventions the project reports.
#pragma once

#include <vector>

namespace radarplace {

// By nearest rank: the smallest sample with at least q (0..1) of all samples at or below
// it. `sorted` must be ascending; 0 for no samples. Latency percentiles, error tables.
double NearestRankQuantile(const std::vector<double>& sorted, double q);
// The same for samples in any order.
double NearestRankQuantileOf(std::vector<double> values, double q);

// Linearly interpolated between the two nearest ranks (q clamped to [0, 1]); 0 for no
// samples. Calibration thresholds, where a smooth function of q matters.
double InterpolatedQuantile(std::vector<double> values, double q);

}  // namespace radarplace
