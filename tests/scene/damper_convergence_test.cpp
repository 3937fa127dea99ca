// The damper's speed-against-error sweep and the selector check, on a light six-hole bed.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "damprig/common/errors.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "damprig/scene/damper_convergence.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;

namespace {

// The Chung scene at 600 rpm, short, with four 5 mm steel beads per driven-gear hole (the
// sweep's damper file with a bead count instead of its fill) written to `dir`.
SceneSpec light_scene(const test::TempDir& dir, double rpm = 600.0) {
  std::ifstream in(test::source_dir() / "configs/dampers/chung_gear_set.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto at = s.find("fill_ratio = 0.36");
  REQUIRE(at != std::string::npos);
  s.replace(at, std::string("fill_ratio = 0.36").size(), "bead_count = 4");
  const auto path = dir / "light.toml";
  std::ofstream(path) << s;
  ConfigDocument doc = load_config_file(test::source_dir() / "configs/scenes/chung2023.toml");
  SceneOverrides ov;
  ov.rpm = rpm;
  ov.duration_s = 0.02;
  ov.set = {"damper.kind=\"particles\"", "run.settle_s=0.02"};
  apply_scene_overrides(doc, ov);
  SceneSpec spec = load_scene(doc);
  spec.damper.dem = path;
  return spec;
}

}  // namespace

TEST_CASE(
    "damper sweep: the reference's own settings reproduce it; bead-free levels dissipate "
    "nothing",
    "[scene][convergence]") {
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

TEST_CASE("selector check: pick, locked bed and 3D reference per scene, refused without beads",
          "[scene][convergence][selector]") {
  test::TempDir dir;
  const SceneSpec spec = light_scene(dir, 1200.0);
  const auto rep = run_selector_check(spec, {{1200.0, "steel_bead", 0.12}}, 30.0);
  REQUIRE(rep.rows.size() == 1);
  const auto& r = rep.rows[0];
  CAPTURE(r.picked.failure, r.reference.failure, r.locked.failure);
  // 12 % of the hole: 81 x 0.12 / 0.36 = 27 beads per hole.
  CHECK(r.beads == 6 * 27);
  REQUIRE(r.picked.ok);
  REQUIRE(r.reference.ok);
  REQUIRE(r.locked.ok);
  CHECK_FALSE(r.reasons.empty());
  CHECK(r.steps_per_contact == Approx(30.0).epsilon(1e-9));
  CHECK(r.rms_error ==
        Approx(std::abs(r.picked.radial_rms - r.reference.radial_rms) / r.reference.radial_rms)
            .epsilon(1e-12));
  CHECK(r.tolerance == Approx(0.05));
  if (r.pick != DamperLevel::kDem3d) CHECK(r.speedup() > 1.0);

  CHECK_THROWS_AS(run_selector_check(spec, {{1200.0, "glass", 0.12}}, 30.0), ConfigError);
  SceneSpec bare = spec;
  bare.damper.kind = "equivalent_mass";
  CHECK_THROWS_AS(run_selector_check(bare, {{1200.0, "steel_bead", 0.12}}, 30.0), ConfigError);
  CHECK_THROWS_AS(run_damper_convergence(bare, {}), ConfigError);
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
  const CompiledScene scene(configure_numerics(steady_operating_point(spec), with_beads.reference));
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
  REQUIRE_THROWS_WITH(compile(spec), Catch::Contains("CompiledScene"));
  const CompiledScene scene(spec);
  CHECK(scene.spec().damper.bed_compiled);
}
