#pragma once
// Small damper specs built in code for the DEM tests: one material pair, one hole.
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_damper_spec.hpp"

namespace damprig::damper::demtest {

/// Steel (E = 210 GPa, nu = 0.3, 7850 kg/m^3) beads and walls, one hole at r_c with the given
/// geometry and bead count, bead-bead and bead-wall interactions (e, mu), no gravity.
DamperSpec steel_spec(int dimension, double r_c, double hole_radius, double length,
                      double bead_diameter, int beads, double e, double mu);

}  // namespace damprig::damper::demtest
