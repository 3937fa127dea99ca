#include "damprig/common/config.hpp"

#include <catch2/catch.hpp>

#include "damprig/common/driver.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using Catch::Matchers::Contains;

namespace {
const char* kScene = R"(# a scene
[sensor]
sample_rate_hz = 5120
noise_floor_m_per_s2 = 0.002
axes = ["x", "y", "z"]

[gear]
teeth = 31
module_m = 0.005

[[conditions]]
rpm = 600
[[conditions]]
rpm = 900
)";
}

TEST_CASE("strict reader returns typed values and accepts integers as numbers", "[config]") {
  auto doc = parse_config(kScene, "scene.toml");
  auto root = ConfigReader::root(doc, "scene");
  auto sensor = root.table("sensor");
  CHECK(sensor.number("sample_rate_hz", Range::positive()) == 5120.0);
  CHECK(sensor.number("noise_floor_m_per_s2", Range::non_negative()) == 0.002);
  CHECK(sensor.strings_or("axes", {}) == std::vector<std::string>{"x", "y", "z"});
  CHECK(sensor.number_or("missing_hz", 7.0) == 7.0);
  sensor.finish();
  auto gear = root.table("gear");
  CHECK(gear.integer("teeth", Range::at_least(5)) == 31);
  CHECK(gear.number("module_m") == 0.005);
  gear.finish();
  auto conds = root.tables("conditions");
  REQUIRE(conds.size() == 2);
  CHECK(conds[1].number("rpm") == 900.0);
  root.finish();
}

TEST_CASE("out-of-range values name file, line, key path and range", "[config]") {
  auto doc = parse_config("[particles]\nradius_m = -0.002\n", "scenes/x.toml");
  auto p = ConfigReader::root(doc, "scene").table("particles");
  CHECK_THROWS_WITH(p.number("radius_m", Range::positive()),
                    "scenes/x.toml:2: scene.particles.radius_m = -0.002: must be > 0");
}

TEST_CASE("a misspelt key is rejected with the nearest valid key", "[config]") {
  auto doc = parse_config("[gear]\nteeht = 31\nmodule_m = 0.005\n", "g.toml");
  auto gear = ConfigReader::root(doc, "scene").table("gear");
  gear.integer_or("teeth", 20);
  gear.number("module_m");
  CHECK_THROWS_WITH(gear.finish(),
                    "g.toml:2: scene.gear.teeht: unknown key; did you mean 'teeth'?");
}

TEST_CASE("wrong types and missing keys are reported", "[config]") {
  auto doc = parse_config("rate_hz = \"fast\"\nn = 2.5\nmode = \"rk5\"\n", "t.toml");
  auto r = ConfigReader::root(doc);
  CHECK_THROWS_WITH(r.number("rate_hz"), "t.toml:1: rate_hz: is a string, expected a number");
  CHECK_THROWS_WITH(r.integer("n"), "t.toml:2: n: is a number, expected an integer");
  CHECK_THROWS_WITH(r.choice("mode", {"rk4", "dp45"}),
                    Contains("mode = \"rk5\": must be one of rk4, dp45"));
  CHECK_THROWS_WITH(r.number("absent_s", Range::closed(0, 1)),
                    Contains("absent_s: required key is missing (must be in [0, 1])"));
  CHECK_THROWS_AS(r.number("absent_s"), ConfigError);
}

TEST_CASE("syntax errors carry line and column", "[config]") {
  CHECK_THROWS_WITH(parse_config("a = 1\nb = = 2\n", "bad.toml"), Contains("bad.toml:2:"));
}

TEST_CASE("overrides set nested keys, array elements, and stay strict", "[config]") {
  auto doc = parse_config(kScene, "scene.toml");
  apply_override(doc, "gear.teeth=37");
  apply_override(doc, "conditions[0].rpm=1200.5");
  apply_override(doc, "gear.material=steel");
  apply_override(doc, "gear.teeh=1");
  auto root = ConfigReader::root(doc, "scene");
  auto gear = root.table("gear");
  CHECK(gear.integer("teeth") == 37);
  CHECK(gear.string("material") == "steel");
  gear.number("module_m");
  CHECK_THROWS_WITH(gear.finish(), Contains("did you mean 'teeth'?"));
  CHECK(root.tables("conditions")[0].number("rpm") == 1200.5);
  CHECK_THROWS_AS(apply_override(doc, "no_equals_sign"), ConfigError);
  CHECK_THROWS_AS(apply_override(doc, "conditions[7].rpm=1"), ConfigError);
}

TEST_CASE("range descriptions", "[config]") {
  CHECK(Range::closed(0, 1).describe() == "must be in [0, 1]");
  CHECK(Range::open_closed(0, 1).describe() == "must be in (0, 1]");
  CHECK(Range::at_least(2).describe() == "must be >= 2");
  CHECK_FALSE(Range::any().contains(std::numeric_limits<double>::infinity()));
  CHECK(edit_distance("kitten", "sitting") == 3);
}

TEST_CASE("old unit spellings are read as the current keys, with a warning naming both",
          "[config]") {
  CHECK(current_unit_spelling("load_torque_nm") == "load_torque_n_m");
  CHECK(current_unit_spelling("density_kg_m3") == "density_kg_per_m3");
  CHECK(current_unit_spelling("gravity_m_s2") == "gravity_m_per_s2");
  CHECK(current_unit_spelling("design_impact_speed_m_s") == "design_impact_speed_m_per_s");
  CHECK(current_unit_spelling("vibration_accel_rad_s2") == "vibration_accel_rad_per_s2");
  CHECK(current_unit_spelling("rate_rad_s") == "rate_rad_per_s");
  CHECK(current_unit_spelling("module_m") == "module_m");
  CHECK(current_unit_spelling("gravity_m_per_s2") == "gravity_m_per_s2");
  CHECK(old_unit_spelling("load_n_m") == "load_nm");
  CHECK(old_unit_spelling("module_m").empty());

  damprig::test::ExpectWarnings w;
  auto doc = parse_config("[materials]\ndensity_kg_m3 = 7850\n", "d.toml");
  auto m = ConfigReader::root(doc, "damper").table("materials");
  CHECK(m.has("density_kg_per_m3"));
  CHECK(m.number("density_kg_per_m3", Range::positive()) == 7850.0);
  m.finish();  // the old key counts as read
  REQUIRE(w.messages().size() == 1);
  CHECK_THAT(w.messages()[0], Contains("d.toml:2") && Contains("damper.materials.density_kg_m3") &&
                                  Contains("damper.materials.density_kg_per_m3"));

  const Uri u = Uri::parse("siggen://?noise_m_s2=0.05&rpm=600");
  CHECK(u.number("noise_m_per_s2", 0.0) == 0.05);
  CHECK(u.query.count("noise_m_s2") == 0);
  REQUIRE(w.messages().size() == 2);
  CHECK_THAT(w.messages()[1], Contains("noise_m_per_s2"));
}
