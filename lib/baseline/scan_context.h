// Scan Context (Kim et al.), the non-learned baseline, as the paper runs it on radar.
//
// Descriptor: the polar scan resampled to `rings` × `sectors` cells (40 × 120). Azimuth
// row a falls in sector ⌊a·S/A⌋ and range bin b (up to max_range_m) in ring ⌊b·R/B'⌋,
// B' the bins inside the range; a cell's value is the MEAN power (/255) of the polar
// samples in it. (Kim's lidar version takes the max height; radar power is noisy
// speckle, and the radar paper describes averaging, so the mean is used.)
// Ring key: the mean of each ring over all sectors (R × 1), invariant to rotation.
//
// Distance between two descriptors (Kim et al. Eq. 5–6): for every column shift s,
// the mean over sectors j of the cosine similarity of query column j and candidate
// column (j − s) mod S, counting only columns that are non-zero in both; the distance is
// 1 − the best mean, and the shift that achieves it is reported. A query that is the
// candidate rotated by r azimuth rows (radar::RollAzimuths) is best aligned at
// s ≈ r·S/A.
//
// Retrieval: candidates are the `num_candidates` map scans nearest in ring key (L2,
// brute force — R = 40 floats per scan), then ranked by the full shift distance.
//
// Thread-safety: all functions are pure; ScanContextMatrix runs its own worker threads.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::baseline {

struct ScanContextOptions {
  int rings = 40;
  int sectors = 120;
  double max_range_m = 0;   // 0 = the scan's full range (num_bins × resolution)
  int num_candidates = 25;  // ring-key candidates per query; 0 = every map scan
  int threads = 0;          // workers for ScanContextMatrix; 0 = hardware concurrency
};

struct ScanContext {
  int rings = 0;
  int sectors = 0;
  std::vector<float> cells;     // rings × sectors, row-major (ring, sector)
  std::vector<float> ring_key;  // rings
  // Column-normalised copy, sector-major (sector, ring), and which columns are non-zero:
  // precomputed so that a distance is only dot products.
  std::vector<float> unit_columns;
  std::vector<uint8_t> column_valid;
};

// Builds the descriptor. Errors: invalid scan (PolarScan::Validate), rings/sectors < 1,
// or fewer azimuths than sectors / bins than rings inside max_range_m.
absl::StatusOr<ScanContext> MakeScanContext(const radar::PolarScan& scan,
                                            const ScanContextOptions& options = {});

// A polar power grid as Scan Context reads it: `azimuths` rows of `bins` bytes, row-major
// (a PolarScan's power, or a wire scan's bytes after their shape was checked).
struct PolarPower {
  const uint8_t* power = nullptr;
  int azimuths = 0;
  int bins = 0;
  double range_resolution_m = 0;
};
// The same descriptor from a bare grid. Errors: an empty grid, rings/sectors < 1, or
// fewer azimuths than sectors / bins than rings inside max_range_m.
absl::StatusOr<ScanContext> MakeScanContext(const PolarPower& scan,
                                            const ScanContextOptions& options = {});

// The descriptor the services re-rank with (server/scan_context_descriptor.h): 40 × 120
// cells over the returns out to the corner of the model's W × W image at
// `metres_per_pixel`, so a scan cropped to the bins that image reads describes exactly
// as the whole one. The client makes it on board for scans it sends as images.
ScanContextOptions ServiceScanContextOptions(int width, double metres_per_pixel);

// The stored form: one byte per cell, round(255 · cell), ring-major. Cells are mean
// power / 255, so the byte is the cell's mean power to the nearest unit; the aligned
// distance of two decoded descriptors differs from the floats' by ~1e-3.
std::string ScanContextCellBytes(const ScanContext& sc);
// Decodes ScanContextCellBytes (ring key and unit columns rebuilt). INVALID_ARGUMENT
// when `bytes` is not rings × sectors long.
absl::StatusOr<ScanContext> ScanContextFromCellBytes(int rings, int sectors,
                                                     std::string_view bytes);

struct AlignedDistance {
  float distance = 1;  // in [0, 2]; 0 = identical up to rotation
  int shift = 0;       // sectors, in [0, S)
};
// Both descriptors must have the same rings × sectors (else distance 1, shift 0).
AlignedDistance ScanContextDistance(const ScanContext& query, const ScanContext& candidate);

// Re-ranking another method's shortlist with Scan Context, as both `radarplace eval
// --rerank-sc` and the map service do it: a shortlisted place's ranking distance d becomes
// d · exp(weight · sc), sc its aligned distance to the query; a place without a comparable
// descriptor, or outside the shortlist, counts as sc = kMaxScanContextDistance, so it
// never overtakes one inside. A product keeps distances comparable across queries, so a
// threshold on them is still one threshold.
inline constexpr float kMaxScanContextDistance = 2;
double ScanContextRerankedDistance(double distance, double scan_context_distance, double weight);

// L2 distance between ring keys.
float RingKeyDistance(const ScanContext& a, const ScanContext& b);

// The query×map matrix as the method sees it: entry (i, j) is the aligned distance
// when j is among query i's ring-key candidates, +infinity otherwise (never retrieved).
// With num_candidates = 0 every pair is scored.
std::vector<float> ScanContextMatrix(const std::vector<ScanContext>& queries,
                                     const std::vector<ScanContext>& map,
                                     const ScanContextOptions& options = {});

}  // namespace radarplace::baseline
