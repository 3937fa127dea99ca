// A damper file on its own drive: the bed settles at rest first, and the run is reported from
// the spin start.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "damprig/common/config.hpp"
#include "damprig/damper/dem_damper_spec.hpp"
#include "damprig/scene/dem_run.hpp"
#include "test_support.hpp"

using namespace damprig;

namespace {

// One hole of 3 mm steel beads, softened and lossy so a test-length settle comes to rest:
// the statics do not depend on the stiffness.
damper::DamperScene soft_hole(double rest_s, double rpm) {
  ConfigDocument doc = load_config_file(test::source_dir() / "configs/dampers/chung_single_hole.toml");
  for (const std::string& a :
       {std::string("drive.rest_settle_s=") + std::to_string(rest_s),
        std::string("drive.speed_rpm=") + std::to_string(rpm), std::string("drive.vibration_hz=0"),
        std::string("drive.spin_up_s=0.02"), std::string("drive.duration_s=0.04"),
        std::string("damper.cavities[0].fill_ratio=0.05"),
        std::string("damper.materials[0].youngs_modulus_gpa=0.5"),
        std::string("damper.materials[1].youngs_modulus_gpa=0.5"),
        std::string("damper.interactions[0].restitution=0.1"),
        std::string("damper.interactions[1].restitution=0.1")})
    apply_override(doc, a);
  return damper::read_damper_scene(doc);
}

}  // namespace

TEST_CASE("damper run: a bed settled at rest loads the wall with its weight m g, and the spin "
          "is audited from its start",
          "[scene][dem][slow]") {
  const auto scene = soft_hole(0.3, 600.0);
  const auto r = scene::run_damper_scene(scene);
  REQUIRE(r.status.ok());
  const double bead_mass = 7850.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(0.0015, 3);
  const double weight = r.beads * bead_mass * 9.81;
  INFO(r.beads << " beads, m g = " << weight << " N, settled load (" << r.settled_load_n[0]
               << ", " << r.settled_load_n[1] << ") N");
  CHECK(r.rest_settle_s == 0.3);
  CHECK(r.settle_cpu_s > 0.0);
  // Gravity pulls the beads down (-y): the wall carries them, the gear feels m g downwards.
  CHECK(r.settled_load_n[1] == Approx(-weight).epsilon(0.01));
  CHECK(std::abs(r.settled_load_n[0]) < 0.02 * weight);
  // The spin's audit starts at the spin: its initial energy is the settled bed's, which has
  // all but stopped, and the audit closes over the spin.
  CHECK(r.total.initial < 1e-3 * r.total.work_walls);
  CHECK(std::abs(r.total.residual()) < 1e-2 * r.total.dissipated());
  CHECK(r.averaged_from_s == Approx(0.32));
}
