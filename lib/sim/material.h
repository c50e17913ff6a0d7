// What a world cell is made of, and how that material scatters a 76–77 GHz beam.
//
// The values are relative radar cross-sections per 0.25 m cell (linear), the
// fraction of power a ray keeps after crossing one cell, and how strongly the
// return depends on the incidence angle. They are plausible orders of magnitude
// (smooth asphalt ≪ grass < foliage ≪ brick facade < metal), not measurements.
#pragma once

#include <cstdint>

namespace radarplace::sim {

enum class Material : uint8_t {
  kGround = 0,      // soil, gardens, gravel: the default surface
  kAsphalt,         // road surface: nearly specular, very weak backscatter
  kPavement,        // paving slabs
  kGrass,           // parks and verges
  kKerb,            // 10 cm kerb step: a faint line along the road edge
  kBuilding,        // facade / interior: strong, opaque
  kBuildingCorner,  // dihedral at a building corner: very strong, isotropic
  kWall,            // brick garden or boundary wall: strong, the beam partly passes over it
  kFence,           // metal railings / wooden fence: moderate, mostly transparent
  kHedge,           // dense foliage: weak, partly transparent
  kFoliage,         // tree canopy: weak, mostly transparent
  kTrunk,           // tree trunk: moderately strong, opaque
  kCount
};

struct MaterialProperties {
  double backscatter;     // linear cross-section per cell at normal incidence
  double transmission;    // fraction of power passing one cell (1 = transparent)
  double specular;        // extra weight of the normal-incidence lobe (cos^24)
  bool ground;            // a surface under the beam (ground clutter), not an obstacle
  bool vegetation;        // scaled by the foray's seasonal foliage factor
};

const MaterialProperties& PropertiesOf(Material m);
const char* MaterialName(Material m);

}  // namespace radarplace::sim
