// The selector against 3D DEM on a scene: a whole 3D reference run, minutes under the
// sanitizers, so it runs in the release build (label slow).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "damprig/common/errors.hpp"
#include "damprig/scene/damper_convergence.hpp"
#include "scene_test_support.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;
using damprig::scene::test_support::light_scene;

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

  CHECK(r.packings() == 1);
  CHECK(r.reference_rms_runs == std::vector<double>{r.reference.radial_rms});

  // Two packings: the means are compared, and each packing's runs are kept.
  const auto two = run_selector_check(spec, {{1200.0, "steel_bead", 0.12}}, 30.0, 2);
  const auto& t = two.rows.at(0);
  REQUIRE(t.reference.ok);
  REQUIRE(t.picked.ok);
  CHECK(t.packings() == 2);
  REQUIRE(t.reference_rms_runs.size() == 2);
  REQUIRE(t.picked_rms_runs.size() == 2);
  // The first packing is the single run's; the second places the beads otherwise.
  CHECK(t.reference_rms_runs[0] == r.reference.radial_rms);
  CHECK(t.reference_rms_runs[1] != t.reference_rms_runs[0]);
  CHECK(t.reference.radial_rms ==
        Approx(0.5 * (t.reference_rms_runs[0] + t.reference_rms_runs[1])).epsilon(1e-14));
  CHECK(t.rms_error ==
        Approx(std::abs(t.picked.radial_rms - t.reference.radial_rms) / t.reference.radial_rms)
            .epsilon(1e-12));
  CHECK_THROWS_AS(run_selector_check(spec, {{1200.0, "steel_bead", 0.12}}, 30.0, 0), ConfigError);

  CHECK_THROWS_AS(run_selector_check(spec, {{1200.0, "glass", 0.12}}, 30.0), ConfigError);
  SceneSpec bare = spec;
  bare.damper.kind = "equivalent_mass";
  CHECK_THROWS_AS(run_selector_check(bare, {{1200.0, "steel_bead", 0.12}}, 30.0), ConfigError);
  CHECK_THROWS_AS(run_damper_convergence(bare, {}), ConfigError);
}
