#include "damprig/gear/gear_geometry.hpp"

#include <cmath>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"

using namespace damprig::gear;

namespace {
// The Chung 2023 pair of model.md section 1.3: 31/37 teeth, module 5, 20 deg, 30 mm face.
GearPairInput chung_pair() {
  GearPairInput in;
  in.z1 = 31;
  in.z2 = 37;
  in.module_m = 0.005;
  in.face_width_m = 0.030;
  return in;
}
}  // namespace

TEST_CASE("gear geometry: base radii and contact ratio of the Chung pair", "[gear]") {
  const GearPairGeometry g = make_pair_geometry(chung_pair());
  // model.md 1.3 quotes 72.826 / 86.922 mm and eps = 1.679 to the digits shown.
  CHECK(g.rb1 * 1e3 == Approx(72.826).margin(5e-4));
  CHECK(g.rb2 * 1e3 == Approx(86.922).margin(5e-4));
  CHECK(g.contact_ratio == Approx(1.679).margin(5e-4));
  CHECK(g.center_distance_m == Approx(0.170).margin(1e-12));
  // The 31T root circle (71.25 mm) lies inside its base circle: the case Tian's integrals
  // do not cover and the straight-flank extension does.
  CHECK(g.rf1 < g.rb1);
  CHECK(g.rf2 < g.rb2);
}

TEST_CASE("gear geometry: ISO 6336 stiffness matches model.md", "[gear]") {
  const GearPairGeometry g = make_pair_geometry(chung_pair());
  // c' = 13.17 and c_gamma_alpha = 19.88 N/(mm um) at b = 30 mm, quoted to 4 digits.
  CHECK(iso6336_single_stiffness(g) == Approx(3.951e8).epsilon(1e-3));
  CHECK(iso6336_mean_stiffness(g) == Approx(5.965e8).epsilon(1e-3));
}

TEST_CASE("gear geometry: potential-energy pair stiffness is plausible", "[gear]") {
  const GearPairGeometry g = make_pair_geometry(chung_pair());
  const double mid = 0.5 * (g.path_start_m + g.path_end_m);
  const PairCompliance c = pair_compliance(g, mid);
  const double k_pair = 1.0 / c.total();
  // The potential-energy method with the Sainsot foundation (rim clamped at the bore) is
  // softer than ISO 6336: about half of c' b for this pair, where the fillet foundation is
  // 80 % of the compliance. Accept 0.35-1.0 of ISO; docs/model.md records the ratio.
  const double k_iso = iso6336_single_stiffness(g);
  CHECK(k_pair > 0.35 * k_iso);
  CHECK(k_pair < 1.0 * k_iso);
  // Hertz term exactly as the formula.
  CHECK(c.hertz == Approx(4 * (1 - 0.09) / (3.141592653589793 * 206e9 * 0.030)).epsilon(1e-12));
  // Every term is a positive compliance.
  CHECK(c.hertz > 0);
  CHECK(c.pinion_tooth > 0);
  CHECK(c.gear_tooth > 0);
  CHECK(c.pinion_foundation > 0);
  CHECK(c.gear_foundation > 0);
  // Bending compliance grows as the contact moves toward the pinion tip.
  const double near_root = pair_compliance(g, g.path_start_m + 1e-4).pinion_tooth;
  const double near_tip = pair_compliance(g, g.path_end_m - 1e-4).pinion_tooth;
  CHECK(near_tip > 2.0 * near_root);
}

TEST_CASE("gear geometry: interference is a ConfigError", "[gear]") {
  GearPairInput in = chung_pair();
  in.z1 = 8;
  in.z2 = 80;
  CHECK_THROWS_AS(make_pair_geometry(in), damprig::ConfigError);
}

TEST_CASE("gear geometry: pair compliance is symmetric in the two gears", "[gear]") {
  // Swapping pinion and gear and mirroring the contact point must give the same pair: this
  // exercises both tooth paths (root inside the base circle for 31T, outside for 80T).
  GearPairInput a = chung_pair();
  a.z2 = 80;
  GearPairInput b = a;
  b.z1 = a.z2;
  b.z2 = a.z1;
  const GearPairGeometry ga = make_pair_geometry(a), gb = make_pair_geometry(b);
  REQUIRE(ga.rf1 < ga.rb1);
  REQUIRE(ga.rf2 > ga.rb2);
  const double loa = ga.center_distance_m * std::sin(ga.working_pressure_angle_rad);
  for (double f : {0.1, 0.5, 0.9}) {
    const double rho = ga.path_start_m + f * (ga.path_end_m - ga.path_start_m);
    const PairCompliance ca = pair_compliance(ga, rho), cb = pair_compliance(gb, loa - rho);
    // Same integrals evaluated in mirrored order: agreement to rounding.
    CHECK(ca.total() == Approx(cb.total()).epsilon(1e-12));
    CHECK(ca.pinion_tooth == Approx(cb.gear_tooth).epsilon(1e-12));
  }
}
