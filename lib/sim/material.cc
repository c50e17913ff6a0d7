#include "lib/sim/material.h"

namespace radarplace::sim {
namespace {

// Indexed by Material. Ground cross-sections are before the grazing-angle loss the
// sensor model applies; obstacle cross-sections are for a whole vertical face.
constexpr MaterialProperties kTable[] = {
    /* kGround         */ {6.0e-7, 1.0, 0.0, true, false},
    /* kAsphalt        */ {6.0e-8, 1.0, 0.0, true, false},
    /* kPavement       */ {2.5e-7, 1.0, 0.0, true, false},
    /* kGrass          */ {1.2e-6, 1.0, 0.0, true, true},
    /* kKerb           */ {3.0e-4, 1.0, 0.0, false, false},
    /* kBuilding       */ {0.25, 0.02, 3.0, false, false},
    /* kBuildingCorner */ {2.5, 0.02, 0.0, false, false},
    /* kWall           */ {0.12, 0.35, 2.0, false, false},
    /* kFence          */ {0.03, 0.6, 4.0, false, false},
    /* kHedge          */ {0.006, 0.72, 0.0, false, true},
    /* kFoliage        */ {0.003, 0.86, 0.0, false, true},
    /* kTrunk          */ {0.08, 0.1, 0.0, false, false},
};
static_assert(sizeof(kTable) / sizeof(kTable[0]) == static_cast<int>(Material::kCount));

constexpr const char* kNames[] = {"ground", "asphalt", "pavement", "grass", "kerb",
                                  "building", "building_corner", "wall", "fence",
                                  "hedge", "foliage", "trunk"};

}  // namespace

const MaterialProperties& PropertiesOf(Material m) { return kTable[static_cast<int>(m)]; }
const char* MaterialName(Material m) { return kNames[static_cast<int>(m)]; }

}  // namespace radarplace::sim
