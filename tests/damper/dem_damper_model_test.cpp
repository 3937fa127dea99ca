// Loading and compiling damper descriptions: strict config, derived coefficients, the
// time-step rule and its refusals.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <string>

#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_damper_spec.hpp"
#include "dem_test_support.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::damper;
using Catch::Matchers::Contains;

TEST_CASE("The Chung single-hole scene loads and compiles", "[damper][config]") {
  const auto scene =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_single_hole.toml");
  const DamperModel m = compile(scene.damper);
  REQUIRE(m.cavities().size() == 1);
  // 36 % of pi 12.5^2 35 mm^3 over the 3 mm bead volume is 437.5 -> 438 beads.
  CHECK(m.bead_count() == 438);
  CHECK(m.cavities()[0].fill_ratio == Approx(0.36).margin(0.001));
  CHECK(m.steps_per_contact() == Approx(30.0));
  // Concave hole wall: R_e = sqrt(R_b R_b R_h/(R_h - R_b)) = 1.5 mm * sqrt(12.5/11).
  CHECK(m.pairs()[1].r_eff == Approx(1.5e-3 * std::sqrt(12.5 / 11.0)).epsilon(1e-12));
  CHECK(m.pairs()[2].r_eff == Approx(1.5e-3).epsilon(1e-12));
  CHECK(m.pairs()[0].r_eff == Approx(0.75e-3).epsilon(1e-12));
  // E* of bead-bead: E/(2(1 - nu^2)).
  CHECK(m.pairs()[0].e_star == Approx(190e9 / (2.0 * (1.0 - 0.305 * 0.305))).epsilon(1e-12));
  CHECK(scene.drive.vibration_hz == 310.0);
  const auto rig =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_rig.toml");
  const DamperModel mr = compile(rig.damper);
  CHECK(mr.cavities().size() == 6);
  CHECK(mr.bead_count() == 6 * 438);
  // Holes equally spaced on the 60 mm circle.
  CHECK(std::hypot(mr.cavities()[3].centre_x, mr.cavities()[3].centre_y) == Approx(0.06));
  CHECK(mr.cavities()[3].centre_x == Approx(-0.06));
}

TEST_CASE("Initial layout: no overlaps, inside the hole, packed outward", "[damper][config]") {
  const auto scene =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_single_hole.toml");
  const DamperModel m = compile(scene.damper);
  const auto& p = m.initial_positions();
  const auto& c = m.cavities()[0];
  double min_d = 1e9, mean_x = 0.0;
  for (int i = 0; i < m.bead_count(); ++i) {
    const double* a = &p[static_cast<std::size_t>(3 * i)];
    CHECK(std::hypot(a[0], a[1]) + c.bead_radius <= c.hole_radius);
    CHECK(std::abs(a[2]) + c.bead_radius <= 0.5 * c.length);
    mean_x += a[0] / m.bead_count();
    for (int j = i + 1; j < m.bead_count(); ++j) {
      const double* b = &p[static_cast<std::size_t>(3 * j)];
      min_d =
          std::min(min_d, std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                    (a[2] - b[2]) * (a[2] - b[2])));
    }
  }
  CHECK(min_d > 2.0 * c.bead_radius);
  CHECK(mean_x > 0.2 * c.hole_radius);  // the hole is at angle 0: outward is +x
}

TEST_CASE("Strict config: unknown keys, ranges and missing pairs are refused with their key",
          "[damper][config]") {
  const std::string base = R"(
[damper]
gear_material = "steel"
[[damper.materials]]
name = "steel"
density_kg_per_m3 = 7850
youngs_modulus_gpa = 210
poisson_ratio = 0.3
[[damper.interactions]]
pair = ["steel", "steel"]
restitution = 0.5
friction = 0.3
[[damper.cavities]]
radius_position_m = 0.06
hole_radius_m = 0.01
length_m = 0.02
bead_diameter_m = 0.003
material = "steel"
)";
  auto load = [](const std::string& text) {
    return compile(read_damper_scene(parse_config(text, "t.toml")).damper);
  };
  CHECK(load(base + "bead_count = 5\n").bead_count() == 5);
  CHECK_THROWS_WITH(load(base + "bead_count = 5\nfil_ratio = 0.3\n"), Contains("fil_ratio"));
  CHECK_THROWS_WITH(load(base + "fill_ratio = 0.9\n"),
                    Contains("damper.cavities[0].fill_ratio") && Contains("(0, 0.74]"));
  CHECK_THROWS_WITH(load(base), Contains("exactly one of fill_ratio"));
  // A fill the lattice cannot hold is refused with the maximum.
  CHECK_THROWS_WITH(load(base + "fill_ratio = 0.70\n"),
                    Contains("cavities[0].fill_ratio") && Contains("holds at most"));
  std::string bad_e = base + "bead_count = 5\n";
  bad_e.replace(bad_e.find("restitution = 0.5"), 17, "restitution = 0.001");
  CHECK_THROWS_WITH(load(bad_e), Contains("restitution") && Contains("[0.01, 1]"));
  std::string other = base + "bead_count = 5\n";
  other.replace(other.find("gear_material = \"steel\""), 23, "gear_material = \"brass\"");
  CHECK_THROWS_WITH(load(other), Contains("gear_material") && Contains("unknown material"));
}

TEST_CASE("Time step: from the shortest contact, a too-coarse dt_s is refused",
          "[damper][config]") {
  auto s = demtest::steel_spec(3, 0.06, 0.01, 0.02, 0.003, 5, 0.5, 0.3);
  const DamperModel m = compile(s);
  // Bead-bead has the shortest contact (m* = m/2, R* = R/2): t_c ~ (m*^2/R*)^(1/5).
  CHECK(m.shortest_contact_pair() == 0);
  CHECK(m.dt() == Approx(m.shortest_contact_time() / 30.0));
  // The largest step the rule allows is accepted ...
  s.time_step.dt_s = m.shortest_contact_time() / kMinStepsPerContact;
  CHECK_NOTHROW(compile(s));
  // ... and anything coarser is refused, naming the key, the bound and the pair.
  s.time_step.dt_s = 1.05 * m.shortest_contact_time() / kMinStepsPerContact;
  CHECK_THROWS_AS(compile(s), ConfigError);
  CHECK_THROWS_WITH(compile(s), Contains("damper.time_step.dt_s") && Contains("must be <=") &&
                                    Contains("bead-bead"));
}

TEST_CASE("Rubber beads keep their real modulus: contact ~0.3 ms, step set by the stiff pair",
          "[damper][config]") {
  const auto scene =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/nbr_single_hole.toml");
  const DamperModel m = compile(scene.damper);
  // NBR (8 MPa, Table 3) on NBR at 1 m/s, R = 1.5 mm: t_c = 2.87 (m*^2/(R* E*^2 v))^(1/5)
  // ~ 0.22 ms.
  CHECK(m.longest_contact_time() > 1.5e-4);
  CHECK(m.longest_contact_time() < 4e-4);
  // Softening below the real modulus would only lengthen contacts; the step rule never
  // softens anything itself.
  CHECK(m.pairs()[0].e_star == Approx(8e6 / (2.0 * (1.0 - 0.47 * 0.47))).epsilon(1e-12));
}

TEST_CASE("Thornton correction is refused for the linear law", "[damper][config]") {
  auto s = demtest::steel_spec(3, 0.06, 0.01, 0.02, 0.003, 5, 0.5, 0.3);
  s.law = LinearSpringDashpotParams{1e-5, 2.0 / 7.0};
  s.contact_end = ContactEnd::kClampedThornton;
  CHECK_THROWS_WITH(compile(s), Contains("damper.contact_end"));
}

TEST_CASE(
    "Initial layout: a hole a few beads wide takes a shifted lattice when the centred one "
    "is too small",
    "[damper][config]") {
  // Chung's best bed: 5 mm beads at 48 % in a 25 x 30 mm hole, 108 beads. The centred FCC
  // lattice holds 75 (fill 0.33); the best shift of it holds 112.
  auto spec =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_gear_set.toml").damper;
  for (auto& c : spec.cavities) c.fill_ratio = 0.48;
  const DamperModel m = compile(spec);
  const auto& c = m.cavities()[0];
  CHECK(c.bead_count == 108);
  CHECK(m.bead_count() == 6 * 108);
  // No bead overlaps another or the walls at the start.
  const auto& p = m.initial_positions();
  double closest = 1e300, outermost = 0.0, deepest = 0.0;
  for (int i = 0; i < c.bead_count; ++i) {
    const auto a = static_cast<std::size_t>(3 * i);
    outermost = std::max(outermost, std::hypot(p[a], p[a + 1]) + c.bead_radius);
    deepest = std::max(deepest, std::abs(p[a + 2]) + c.bead_radius);
    for (int j = i + 1; j < c.bead_count; ++j) {
      const auto b = static_cast<std::size_t>(3 * j);
      closest =
          std::min(closest, std::hypot(p[a] - p[b], p[a + 1] - p[b + 1], p[a + 2] - p[b + 2]));
    }
  }
  CHECK(closest >= 2.0 * c.bead_radius);
  CHECK(outermost <= c.hole_radius);
  CHECK(deepest <= 0.5 * c.length);
  // Beyond what any shift holds it is still refused with the maximum.
  for (auto& cv : spec.cavities) cv.fill_ratio = 0.55;
  CHECK_THROWS_WITH(compile(spec), Contains("holds at most 112"));
}

TEST_CASE(
    "Overlap bound: the file's ratio, or twice a design-speed impact's overlap for soft beads",
    "[damper][config]") {
  auto spec =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_gear_set.toml").damper;
  // Steel at 1 m/s overlaps 0.1-0.2 % of the radius: the file's 2 % holds.
  const DamperModel steel = compile(spec);
  CHECK(steel.cavities()[0].max_overlap == Approx(0.02 * 0.0025).epsilon(1e-12));
  // NBR (E = 8 MPa): (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) on the bead-bead pair (m* = m/2,
  // R* = R/2, E* = E / (2 (1 - nu^2))) is 4.9 % of the radius; the bound is twice that.
  for (auto& c : spec.cavities) c.material = "nbr";
  const DamperModel nbr = compile(spec);
  const double r = 0.0025, m = 1000.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double e_star = 8e6 / (2.0 * (1.0 - 0.47 * 0.47));
  const double design = std::pow(15.0 * 0.5 * m / (16.0 * e_star * std::sqrt(0.5 * r)), 0.4);
  CHECK(design / r == Approx(0.049).epsilon(0.02));
  CHECK(nbr.cavities()[0].max_overlap == Approx(2.0 * design).epsilon(1e-9));
}
