#include "lib/radar/query_views.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "lib/common/lateral_pixels.h"
#include "lib/radar/image_shift.h"
#include "lib/radar/quarter_turn.h"

namespace radarplace::radar {

absl::Status ValidateQuerySearch(const QuerySearch& search, int width, double metres_per_pixel,
                                 const char* lateral_field) {
  if (search.headings != 1 && search.headings != 2 && search.headings != 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("headings: expected 1, 2 or 4, got ", search.headings));
  }
  if (!std::isfinite(search.lateral_m) || search.lateral_m < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(lateral_field, ": expected 0 or a positive distance in metres, got ",
                     search.lateral_m));
  }
  if (ValidLateralDistance(search.lateral_m, width, metres_per_pixel)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      lateral_field, ": ", LateralDistanceError(search.lateral_m, width, metres_per_pixel)));
}

std::string DescribeQuerySearch(const QuerySearch& search) {
  return absl::StrCat(search.headings, " heading(s)",
                      search.lateral_m > 0
                          ? absl::StrCat(" x 3 lateral views (", search.lateral_m, " m)")
                          : "");
}

std::vector<QueryView> QueryViews(const QuerySearch& search, double metres_per_pixel) {
  const int px =
      search.lateral_m > 0 ? static_cast<int>(LateralPixels(search.lateral_m, metres_per_pixel)) : 0;
  std::vector<QueryView> views;
  for (int h = 0; h < search.headings; ++h) {
    const int turns = h * 4 / search.headings;
    views.push_back({turns, 0.0, 0});
    if (px > 0) {
      views.push_back({turns, px * metres_per_pixel, px});
      views.push_back({turns, -px * metres_per_pixel, -px});
    }
  }
  return views;
}

void RenderQueryViews(const float* as_driven, int w, const std::vector<QueryView>& views,
                      float* out) {
  const size_t pixels = static_cast<size_t>(w) * w;
  if (views.empty()) return;
  if (out != as_driven) std::copy(as_driven, as_driven + pixels, out);
  // Turned images first (from view 0, which is never overwritten), then each turned
  // image's lateral views from it.
  size_t turned = 0;  // index of the current heading's unshifted view
  for (size_t v = 1; v < views.size(); ++v) {
    if (views[v].lateral_offset_px == 0) {
      TurnQuarters(out, w, views[v].quarter_turns, out + v * pixels);
      turned = v;
    } else {
      // A sensor d pixels to the right sees the scene d pixels further left.
      ShiftImage(out + turned * pixels, w, -views[v].lateral_offset_px, 0, out + v * pixels);
    }
  }
}

}  // namespace radarplace::radar
