#include <catch2/catch.hpp>

#include "damprig/calibration/parameter.hpp"
#include "damprig/common/errors.hpp"

using namespace damprig;
using namespace damprig::calibration;

TEST_CASE("default bounds are the physically sensible ranges", "[calibration]") {
  const auto e = default_parameter("restitution_pw");
  CHECK(e.lo == 0.05);
  CHECK(e.hi == 0.95);
  const auto mu = default_parameter("friction_pp");
  CHECK(mu.lo == 0.05);
  CHECK(mu.hi == 1.0);
  CHECK_THROWS_AS(default_parameter("restitution"), ConfigError);
}

TEST_CASE("fit and bounds options parse, and bad items are refused", "[calibration]") {
  const auto ps = parse_parameters("restitution_pw, friction_pw", {"friction_pw=0.1:0.8"});
  REQUIRE(ps.size() == 2);
  CHECK(ps[0].name == "restitution_pw");
  CHECK(ps[1].lo == 0.1);
  CHECK(ps[1].hi == 0.8);
  CHECK(ps[1].to_unit(0.45) == Approx(0.5));
  CHECK_THROWS_AS(parse_parameters("", {}), ConfigError);
  CHECK_THROWS_AS(parse_parameters("friction_pw,friction_pw", {}), ConfigError);
  CHECK_THROWS_AS(parse_parameters("friction_pw", {"restitution_pw=0.1:0.5"}), ConfigError);
  CHECK_THROWS_AS(parse_parameters("friction_pw", {"friction_pw=0.5:0.1"}), ConfigError);
  CHECK_THROWS_AS(parse_parameters("restitution_pw", {"restitution_pw=0:0.5"}), ConfigError);
  CHECK_THROWS_AS(parse_parameters("friction_pw", {"friction_pw=a:b"}), ConfigError);
}
