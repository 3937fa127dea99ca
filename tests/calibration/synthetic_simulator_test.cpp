#include <cmath>

#include <catch2/catch.hpp>

#include "damprig/calibration/synthetic_simulator.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"

using namespace damprig;
using namespace damprig::calibration;

TEST_CASE("synthetic rig: seeded, noise-free when asked, e inert when k_e = 0", "[calibration]") {
  SyntheticSpec spec;
  spec.noise_rel = 0.0;
  spec.restitution_effect = 0.0;
  const SyntheticSimulator sim(spec);
  CHECK(sim.features().size() == 9);
  const auto a = sim.evaluate({{"restitution_pw", 0.2}, {"friction_pw", 0.4}}, 1).features;
  const auto b = sim.evaluate({{"restitution_pw", 0.9}, {"friction_pw", 0.4}}, 2).features;
  CHECK(a == b);
  const auto c = sim.evaluate({{"restitution_pw", 0.2}, {"friction_pw", 0.5}}, 1).features;
  CHECK(a != c);
  // radial_rms at 400 rpm, mu = 0.4: 1 + 1.5 exp(-2.5 * 0.4 * 2/3) + 0.3 * 0.3 * 2/3.
  CHECK(a[0] == Approx(1.0 + 1.5 * std::exp(-2.0 / 3.0) + 0.06).epsilon(1e-12));
  CHECK_THROWS_AS(sim.evaluate({{"stiffness", 1.0}}, 1), ConfigError);

  SyntheticSpec noisy;
  const SyntheticSimulator ns(noisy);
  CHECK(ns.evaluate({}, 5).features == ns.evaluate({}, 5).features);
  CHECK(ns.evaluate({}, 5).features != ns.evaluate({}, 6).features);
}

TEST_CASE("synthetic rig reads its table strictly", "[calibration]") {
  auto doc = parse_config(R"(
[synthetic]
noise_rel = 0.01
[[synthetic.conditions]]
rpm = 300
[[synthetic.conditions]]
rpm = 1000
locked = true
)",
                          "mem");
  auto spec = read_synthetic_spec(ConfigReader::root(doc).table("synthetic"));
  REQUIRE(spec.conditions.size() == 2);
  CHECK(spec.conditions[0].id == "rpm300");
  CHECK(spec.conditions[1].locked);
  auto bad = parse_config("[synthetic]\nnoise_rell = 0.01\n", "mem");
  CHECK_THROWS_AS(read_synthetic_spec(ConfigReader::root(bad).table("synthetic")), ConfigError);
}
