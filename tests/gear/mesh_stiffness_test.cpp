#include "damprig/gear/mesh_stiffness.hpp"

#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

using namespace damprig::gear;

TEST_CASE("mesh stiffness: rectangular wave mean and harmonics", "[gear]") {
  const double ks = 1.0, kd = 2.0, d = 0.679;
  const MeshStiffness k = MeshStiffness::rectangular(ks, kd, d);
  CHECK(k.mean() == Approx(ks + (kd - ks) * d).epsilon(1e-9));
  // |c_n| = 2 dk/(n pi) |sin(n pi d)| (model.md 1.2); the quadrature uses 20000 points, so
  // the jump sampling error is about 1/20000 of dk.
  for (int n = 1; n <= 5; ++n) {
    const double expected =
        2.0 * (kd - ks) / (n * std::numbers::pi) * std::abs(std::sin(n * std::numbers::pi * d));
    CHECK(k.harmonic(n) == Approx(expected).margin(2e-4));
  }
  // model.md: 32.0, 17.1, 1.5, 7.3, 7.2 % of the mean for n = 1..5.
  CHECK(k.harmonic(1) / k.mean() == Approx(0.320).margin(1e-3));
  CHECK(k.harmonic(2) / k.mean() == Approx(0.171).margin(1e-3));
}

TEST_CASE("mesh stiffness: pair sum has jumps at entry and exit only", "[gear]") {
  const double eps = 1.6;
  // A pair function that rises linearly: the sum is smooth inside each segment.
  const MeshStiffness k = MeshStiffness::from_pair(
      eps, [](double s) { return 1.0 + s; }, 32);
  REQUIRE(k.n_segments() == 2);
  CHECK(k.breakpoints()[1] == Approx(0.6).margin(1e-12));
  // In [0, 0.6) two pairs: (1 + u) + (1 + u + 1) = 3 + 2u; in [0.6, 1) one pair: 1 + u + ... the
  // pair that entered at 0 only: 1 + u.
  CHECK(k.eval(0, 0.3).k == Approx(3.0 + 0.6).epsilon(1e-6));
  CHECK(k.eval(0, 0.3).dk_dp == Approx(2.0).epsilon(1e-6));
  CHECK(k.eval(1, 0.8).k == Approx(1.8).epsilon(1e-6));
  // Frozen evaluation holds the end value outside the segment.
  CHECK(k.eval(1, 1.05).k == Approx(k.eval(1, 1.0 - 1e-12).k).epsilon(1e-6));
}

TEST_CASE("mesh stiffness: sinusoid in closed form", "[gear]") {
  const MeshStiffness k = MeshStiffness::sinusoidal(5e8, 0.2);
  CHECK(k.eval(0, 0.0).k == Approx(6e8));
  CHECK(k.eval(0, 0.5).k == Approx(4e8));
  CHECK(k.mean() == Approx(5e8).epsilon(1e-9));
  CHECK(k.harmonic(1) == Approx(1e8).epsilon(1e-6));
}
