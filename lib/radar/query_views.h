// The views a query scan is searched at. A Cartesian embedding is neither
// heading-invariant nor tolerant of a whole lane's offset, so a query is embedded as
// several views and each place keeps its nearest:
//   - heading search turns the image by quarter turns (a road driven the other way);
//   - lateral search also tries every heading as a sensor one lane to the right and one
//     lane to the left would see it (a road driven in another lane than the teach run).
// Views are heading-major: for heading h, as turned, then right, then left. Torch-free.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::radar {

struct QuerySearch {
  int headings = 1;          // 1 (as driven), 2 (also turned 180°) or 4 (every quarter turn)
  double lateral_m = 0;      // sideways distance of the lateral views; 0 = no lateral search
};

struct QueryView {
  int quarter_turns = 0;          // clockwise quarter turns of the image
  // The view is the turned image as seen from a sensor this far to its right (+) or
  // left (−), in metres as rendered (whole pixels); 0 = where the sensor was.
  double lateral_offset_m = 0;
  int lateral_offset_px = 0;
};

// Whether `search` can be rendered on W×W images of `metres_per_pixel`: headings 1, 2
// or 4, and a lateral distance that is 0 or at least one pixel and under half the image.
// Errors name the field ("headings", or `lateral_field` for lateral_m) with what was
// expected and what was got.
absl::Status ValidateQuerySearch(const QuerySearch& search, int width, double metres_per_pixel,
                                 const char* lateral_field = "lateral_m");

// For reports: "2 heading(s)", or "2 heading(s) x 3 lateral views (3.5 m)".
std::string DescribeQuerySearch(const QuerySearch& search);

// The views of `search` in order (precondition: ValidateQuerySearch is OK).
std::vector<QueryView> QueryViews(const QuerySearch& search, double metres_per_pixel);

// Writes every view of the W×W image `as_driven` into `out` (views × W² floats, in
// QueryViews order). `out` may begin at `as_driven`: view 0 is the image itself.
void RenderQueryViews(const float* as_driven, int w, const std::vector<QueryView>& views,
                      float* out);

}  // namespace radarplace::radar
