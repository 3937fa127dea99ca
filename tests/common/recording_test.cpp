#include "damprig/common/recording.hpp"

#include <catch2/catch.hpp>

using namespace damprig;

TEST_CASE("gear-mesh and shaft frequencies follow the rpm shaft", "[recording]") {
  GearTrain g{31, 37, "input"};
  CHECK(g.mesh_frequency_hz(600.0) == Approx(310.0).epsilon(1e-15));
  CHECK(g.shaft_frequency_hz(600.0, "input") == Approx(10.0));
  CHECK(g.shaft_frequency_hz(600.0, "output") == Approx(310.0 / 37.0));
  GearTrain out{31, 37, "output"};
  CHECK(out.mesh_frequency_hz(600.0) == Approx(370.0));
  CHECK(std::isnan(GearTrain{}.mesh_frequency_hz(600.0)));
}

TEST_CASE("utc timestamps carry microseconds", "[recording]") {
  auto [iso, ns] = utc_now();
  CHECK(iso.size() == std::string("2026-01-01T00:00:00.000000Z").size());
  CHECK(iso.back() == 'Z');
  CHECK(ns > 1700000000LL * 1000000000LL);
}
