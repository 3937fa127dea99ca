#include "damprig/gear/model.hpp"

#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;

namespace {
SceneSpec chung() { return load_scene_file(test::source_dir() / "configs/scenes/chung2023.toml"); }
}  // namespace

TEST_CASE("model: potential-energy mesh stiffness against ISO 6336", "[gear]") {
  const Model m = compile(chung());
  // Two independent estimates: the potential-energy method (rim clamped at the bore) is the
  // softer, about half of ISO 6336 here; the rig's own MBD model used an average normal
  // mesh stiffness of 3.27e8 N/m (Chung et al. 2023, Table 1), within 15 % of ours.
  const double ratio = m.stiffness.mean() / m.k_iso_mean;
  CHECK(ratio > 0.35);
  CHECK(ratio < 1.0);
  CHECK(m.stiffness.mean() == Approx(3.27e8).epsilon(0.15));
  // Double-pair zone stiffer than the single-pair zone.
  const double d = m.stiffness.breakpoints()[1];
  CHECK(d == Approx(m.geometry.contact_ratio - 1.0).margin(1e-9));
  CHECK(m.stiffness.eval(0, 0.5 * d).k > 1.4 * m.stiffness.eval(1, 0.5 * (1 + d)).k);
}

TEST_CASE("model: equivalent mass changes mass and inertia exactly", "[gear]") {
  SceneSpec s = chung();
  s.pinion.mass_kg = 0;  // let the body come from the disc so both paths are computed
  s.gear.mass_kg = 0;
  s.damper.kind = "none";
  const Model bare = compile(s);
  s.damper.kind = "equivalent_mass";
  const Model eq = compile(s);
  const double pi = std::numbers::pi;
  for (const auto& c : s.damper.cavities) {
    const double mb = s.damper.fill_ratio * pi * c.hole_radius_m * c.hole_radius_m *
                      c.hole_depth_m * s.damper.bead_density_kg_per_m3;
    const double dm = c.count * mb;
    const double dJ =
        c.count * mb *
        (c.pitch_radius_m * c.pitch_radius_m + 0.5 * c.hole_radius_m * c.hole_radius_m);
    const int th = c.body == "pinion" ? kTheta1 : kTheta2;
    const int x = c.body == "pinion" ? kX1 : kX2;
    // Same arithmetic in a different order: agreement to rounding.
    CHECK(eq.mass[th] - bare.mass[th] == Approx(dJ).epsilon(1e-12));
    CHECK(eq.mass[x] - bare.mass[x] == Approx(dm).epsilon(1e-12));
    CHECK(eq.mass[x + 1] - bare.mass[x + 1] == Approx(dm).epsilon(1e-12));
  }
  // The beads of the 36 % reference fill: 6 holes of 15 mm radius, 35 mm deep on the pinion.
  CHECK(eq.added_pinion.mass_kg ==
        Approx(6 * 0.36 * pi * 0.015 * 0.015 * 0.035 * 7850).epsilon(1e-12));
  // m_e falls when the gears get heavier.
  CHECK(eq.effective_mass > bare.effective_mass);
}

TEST_CASE("model: modes, step and stability check", "[gear]") {
  const Model m = compile(chung());
  REQUIRE(!m.modes.frequencies_hz.empty());
  // The torsional mesh mode of this pair lies near 3.2 kHz (model.md finding 4); with the
  // lateral DOFs the highest mode is above it.
  CHECK(m.modes.max_frequency_hz > 2500.0);
  CHECK(m.stability_product <= 2.785);
  CHECK(m.grid_rate_hz == Approx(m.output_rate_hz * m.grid_decimation));
  // Output grid is an exact multiple of 5120 Hz and the step an exact fraction of it.
  CHECK(m.output_rate_hz == 5120.0);
  CHECK(m.dt * m.grid_rate_hz * m.substeps == Approx(m.grid_per_step).epsilon(1e-14));

  SceneSpec coarse = chung();
  coarse.numerics.steps_per_shortest_period = 1.0;
  coarse.numerics.steps_per_mesh_period = 2.0;
  try {
    compile(coarse);
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("steps_per_shortest_period") != std::string::npos);
  }
}

TEST_CASE("model: invalid combinations name their key", "[gear]") {
  SceneSpec s = chung();
  s.damper.cavities[0].pitch_radius_m = 0.065;  // 65 + 15 mm crosses the 71.25 mm root circle
  try {
    compile(s);
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("damper.cavities[0].pitch_radius_mm") != std::string::npos);
  }
  SceneSpec a = chung();
  a.sensor.anti_alias_cutoff_hz = 3000;
  CHECK_THROWS_AS(compile(a), ConfigError);
}
