// A picture of the simulated city (north up) with every foray's trajectory drawn
// and labelled, so a person can see what was generated.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/sim/city.h"
#include "lib/sim/foray_writer.h"

namespace radarplace::sim {

// Writes a colour PNG at `metres_per_pixel`. Errors name the file.
absl::Status WriteWorldImage(const std::string& path, const City& city, const std::vector<ForayPlan>& plans,
                             double metres_per_pixel = 1.0);

}  // namespace radarplace::sim
