#include "dem_test_support.hpp"

namespace damprig::damper::demtest {

DamperSpec steel_spec(int dimension, double r_c, double hole_radius, double length,
                      double bead_diameter, int beads, double e, double mu) {
  DamperSpec s;
  s.source = "test";
  s.dimension = dimension;
  s.gear_material = "steel";
  s.materials.push_back({"steel", 7850.0, 210e9, 0.3});
  s.interactions.push_back({"steel", "steel", e, mu, 0.0});
  DemCavitySpec c;
  c.radius_position_m = r_c;
  c.hole_radius_m = hole_radius;
  c.length_m = length;
  c.bead_diameter_m = bead_diameter;
  c.material = "steel";
  c.bead_count = beads;
  s.cavities.push_back(c);
  return s;
}

}  // namespace damprig::damper::demtest
