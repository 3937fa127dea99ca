// The level selector's rules, with the scene numbers of model research section 3.4.
#include <catch2/catch.hpp>

#include <string>

#include "damprig/damper/dem_selector.hpp"
#include "dem_test_support.hpp"
#include "test_support.hpp"

using namespace damprig::damper;
using Catch::Matchers::Contains;

namespace {

DamperModel chung() {
  return compile(
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_single_hole.toml")
          .damper);
}

std::string joined(const DamperSelection& s) {
  std::string out;
  for (const auto& r : s.reasons) out += r + "\n";
  return out;
}

}  // namespace

TEST_CASE("Selector: smooth mesh vibration at 1000 rpm locks the bed", "[damper][selector]") {
  DamperSelectorInput in;
  in.speed_rpm = 1000.0;
  in.peak_angular_accel_rad_per_s2 = 150.0;  // 1 um DTE at 517 Hz: ~150 rad/s^2
  const auto s = select_damper_level(chung(), in);
  CHECK(s.level == DamperLevel::kLockedBed);
  // S = 150/(0.85 * 104.7^2) = 0.016 (bead-wall mu 0.85), L = 9.81/(104.7^2 * 0.06) = 0.0149.
  CHECK(s.slip_number == Approx(150.0 / (0.85 * 104.72 * 104.72)).epsilon(1e-3));
  CHECK(s.lift_number == Approx(9.81 / (104.72 * 104.72 * 0.06)).epsilon(1e-3));
  CHECK_THAT(joined(s), Contains("locked_bed") && Contains("no damping expected"));
}

TEST_CASE("Selector: intermittent slip -> pendulum, strong slip -> DEM, low speed -> slug",
          "[damper][selector]") {
  const DamperModel m = chung();
  DamperSelectorInput in;
  in.speed_rpm = 600.0;
  const double mu_w2 = 0.85 * 62.83 * 62.83;  // the file's bead-wall mu (Table 3) x Omega^2
  in.peak_angular_accel_rad_per_s2 = 1.0 * mu_w2;  // S = 1
  CHECK(select_damper_level(m, in).level == DamperLevel::kFrictionPendulum);
  in.peak_angular_accel_rad_per_s2 = 3.0 * mu_w2;  // S = 3
  CHECK(select_damper_level(m, in).level == DamperLevel::kDem2d);
  in.tolerance = 0.01;
  CHECK(select_damper_level(m, in).level == DamperLevel::kDem3d);
  // 100 rpm: below sqrt(g/(mu r_c)) = 13.9 rad/s = 132 rpm, 438 beads -> slug.
  in = DamperSelectorInput{};
  in.speed_rpm = 100.0;
  const auto s = select_damper_level(m, in);
  CHECK(s.level == DamperLevel::kPlasticSlug);
  CHECK_THAT(joined(s), Contains("gravity tumbling"));
}

TEST_CASE("Selector: rubber beads and calibration force dem3d, override wins",
          "[damper][selector]") {
  const DamperModel nbr = compile(
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/nbr_single_hole.toml")
          .damper);
  DamperSelectorInput in;
  in.speed_rpm = 1000.0;
  in.mesh_period_s = 1.0 / 517.0;
  auto s = select_damper_level(nbr, in);
  CHECK(s.level == DamperLevel::kDem3d);
  CHECK_THAT(joined(s), Contains("soft beads"));
  in = DamperSelectorInput{};
  in.speed_rpm = 1000.0;
  in.needs_restitution = true;
  CHECK(select_damper_level(chung(), in).level == DamperLevel::kDem3d);
  in.override_level = DamperLevel::kLockedBed;
  s = select_damper_level(chung(), in);
  CHECK(s.level == DamperLevel::kLockedBed);
  CHECK_THAT(joined(s), Contains("override: locked_bed instead of dem3d"));
}

TEST_CASE("Selector: a rattling gear pair is noted, not escalated", "[damper][selector]") {
  const DamperModel m = chung();
  DamperSelectorInput in;
  in.speed_rpm = 1000.0;
  in.peak_angular_accel_rad_per_s2 = 150.0;  // S = 0.016: locked
  in.mesh_separated_fraction = 0.01;         // at the threshold: no note
  auto s = select_damper_level(m, in);
  CHECK(s.level == DamperLevel::kLockedBed);
  CHECK_THAT(joined(s), !Contains("rattle"));
  in.mesh_separated_fraction = 0.87;  // chung2023 at 1200 rpm
  s = select_damper_level(m, in);
  // The level follows the regime numbers; the scatter between packings is said.
  CHECK(s.level == DamperLevel::kLockedBed);
  CHECK_THAT(joined(s), Contains("open 87.0 % of the time (rattle)") &&
                            Contains("compare means over packings"));
}
