// The damper's speed-against-error sweep and the gear sweep on a particle scene, on a light
// six-hole bed (the selector check is in selector_check_test.cpp).
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "damprig/common/errors.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "damprig/scene/damper_convergence.hpp"
#include "scene_test_support.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;
using damprig::scene::test_support::light_scene;

// [slow]: 3D DEM runs, 8 s in a release build and 5 min under the sanitizers, whose suite
// covers the same DEM kernels through the damper tests.
TEST_CASE(
    "damper sweep: the reference's own settings reproduce it, bead-free levels dissipate "
    "nothing",
    "[scene][convergence][slow]") {
  test::TempDir dir;
  DamperConvergenceCase same = damper_reference_case();
  same.label = "reference again";
  const std::vector<DamperConvergenceCase> cases = {
      same,
      {"locked_bed", DamperLevel::kLockedBed, 30.0, 1.0, false},
      {"none", DamperLevel::kNone, 30.0, 1.0, false},
      {"dem3d E x 0.01", DamperLevel::kDem3d, 30.0, 0.01, false},
  };
  const auto rep = run_damper_convergence(light_scene(dir), cases);
  CHECK(rep.beads == 24);
  REQUIRE(rep.reference_run.ok);
  CHECK(rep.reference_run.steps_per_contact == Approx(100.0).epsilon(1e-9));
  CHECK(rep.reference_run.radial_rms > 0.1);
  CHECK(rep.reference_run.harmonics.size() == 6);  // 310 Hz mesh, 2 kHz anti-alias cutoff
  // Four beads per hole settling onto the wall: the DEM dissipates, its audit closes.
  CHECK(rep.reference_run.dissipated_power_w > 0.0);
  CHECK(rep.reference_run.energy_residual_ratio < 1e-3);
  REQUIRE(rep.rows.size() == cases.size());
  for (const auto& r : rep.rows) {
    CAPTURE(r.config.label, r.run.failure);
    REQUIRE(r.run.ok);
  }
  // Deterministic: the same configuration gives the same bits.
  CHECK(rep.rows[0].rms_error == 0.0);
  CHECK(rep.rows[0].power_error == 0.0);
  CHECK(rep.rows[0].run.dissipated_power_w == rep.reference_run.dissipated_power_w);
  // A locked bed and no bed dissipate nothing: their power error is the whole reference.
  for (std::size_t i : {1u, 2u}) {
    CHECK(rep.rows[i].run.dissipated_power_w == 0.0);
    CHECK(rep.rows[i].power_error == Approx(1.0).epsilon(1e-12));
    CHECK(rep.rows[i].run.dt_s == 0.0);
  }
  // Without the bed's 0.1 kg the housing sees a different gear.
  CHECK(rep.rows[2].rms_error > rep.rows[1].rms_error);
  // Softening stretches the contact (E^-2/5: 0.01 -> 6.3x) and the step with it, and the row
  // runs: its overlap bound grew with the softening.
  CHECK(rep.rows[3].run.dt_s / (rep.reference_run.dt_s * 100.0 / 30.0) ==
        Approx(std::pow(0.01, -0.4)).epsilon(1e-6));
}

TEST_CASE("gear sweep on a particle scene: every row keeps the beads, as simulate runs them",
          "[scene][convergence]") {
  test::TempDir dir;
  SceneSpec spec = light_scene(dir);
  spec.damper.level = "locked_bed";
  const std::vector<ConvergenceCase> cases = {{"rk4 T_min/20", "rk4", 1, 20, 0}};
  const auto with_beads = run_convergence(spec, cases);
  CHECK(with_beads.damper_level == "locked_bed");
  // The reference is the scene exactly as simulate runs it at the reference numerics.
  const SceneModel scene(configure_numerics(steady_operating_point(spec), with_beads.reference));
  const auto sim = SceneRun(scene).run();
  CHECK(housing_measures(scene.model(), sim.acceleration).radial_rms ==
        with_beads.reference_rms);  // same runs, bit for bit
  // Without the beads the housing moves differently: the 24 locked beads (37 g) change the
  // gear's mass by 1.3 %; the sweep used to print the bead-free number for both.
  spec.damper.kind = "none";
  const auto without = run_convergence(spec, cases);
  CHECK(without.damper_level == "none");
  CHECK(with_beads.reference_rms != without.reference_rms);
  REQUIRE(with_beads.rows.size() == 1);
  CHECK(with_beads.rows[0].ok);
  CHECK(with_beads.rows[0].rms_error < 1e-2);
}

TEST_CASE("a particle scene compiled without its beads is refused", "[scene]") {
  test::TempDir dir;
  const SceneSpec spec = light_scene(dir);
  REQUIRE_THROWS_WITH(compile(spec), Catch::Contains("SceneModel"));
  const SceneModel scene(spec);
  CHECK(scene.spec().damper.bed_compiled);
}
