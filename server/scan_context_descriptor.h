// Scan Context as the services use it to re-rank a query's nearest places.
//
// The embedding service describes every polar scan it embeds (Embedding.scan_context,
// on the as-driven family): Scan Context's 40 rings × 120 sectors of mean power over the
// returns out to the corner of the model's image, so that a scan a client cropped to
// ModelInfo.bins_needed_oxford describes exactly as the whole scan does. Cells travel and
// are stored as bytes (mean power 0..255). The map service keeps each teach place's
// descriptor with its family and re-ranks a query's nearest places with it
// (localizer.h, ScanContextRerank).
//
// Thread-safe: pure functions.
#pragma once

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/baseline/scan_context.h"
#include "radarplace/v1/scan.pb.h"

namespace radarplace::server {

// Re-ranking a query's nearest places with Scan Context (the descriptors above):
// each of the first `candidates` places' ranking distance d becomes d · exp(weight · sc),
// sc the aligned Scan Context distance of the query and teach scans in [0, 2]; a
// shortlisted place without a comparable descriptor counts as sc = 2, the largest, as
// does every place beyond the shortlist, which therefore stays behind it. A query without
// a descriptor (Cartesian input, a family sent without one) is not re-ranked.
struct ScanContextRerank {
  int candidates = 0;  // shortlist per query; 0 = off
  double weight = 8;
};

// What a place may store (place::kMaxScanContextBytes, less the descriptor's own fields).
inline constexpr size_t kMaxScanContextCells = 60000;

// The descriptor of a polar scan whose shape ScanDecoder has accepted, made with
// `options` (baseline::ServiceScanContextOptions of the model). Rows flagged invalid
// are described as recorded, as the network sees them. Errors: a scan with fewer
// azimuths than sectors or bins than rings inside the range.
absl::StatusOr<v1::ScanContextDescriptor> DescribePolarScan(
    const v1::PolarScan& scan, const baseline::ScanContextOptions& options);

// A descriptor that came with a family (an upload or a query): rings and sectors
// 1..1024 and at most kMaxScanContextCells cells, cells rings × sectors bytes, a finite
// range > 0. INVALID_ARGUMENT naming
// `field` otherwise.
absl::Status CheckScanContext(const v1::ScanContextDescriptor& descriptor,
                              const std::string& field);

// The descriptor as Scan Context compares it (ring key and unit columns rebuilt); the
// descriptor must have passed CheckScanContext.
absl::StatusOr<baseline::ScanContext> DecodeScanContext(const v1::ScanContextDescriptor& d);

// Whether two descriptors describe alike (rings, sectors and range), so that their
// distance means something.
bool ComparableScanContexts(const v1::ScanContextDescriptor& a,
                            const v1::ScanContextDescriptor& b);

}  // namespace radarplace::server
