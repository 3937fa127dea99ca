#include <algorithm>
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/calibration/design.hpp"

using namespace damprig::calibration;

TEST_CASE("Latin hypercube puts exactly one point in each bin of each axis", "[calibration]") {
  const int n = 17, d = 3;
  const auto pts = latin_hypercube(n, d, 42);
  REQUIRE(pts.size() == static_cast<std::size_t>(n * d));
  for (int k = 0; k < d; ++k) {
    std::vector<int> bins(n, 0);
    for (int i = 0; i < n; ++i) {
      const double v = pts[static_cast<std::size_t>(i * d + k)];
      REQUIRE(v >= 0.0);
      REQUIRE(v < 1.0);
      ++bins[static_cast<std::size_t>(std::floor(v * n))];
    }
    CHECK(std::all_of(bins.begin(), bins.end(), [](int b) { return b == 1; }));
  }
  // Same seed, same design; another seed, another design.
  CHECK(latin_hypercube(n, d, 42) == pts);
  CHECK(latin_hypercube(n, d, 43) != pts);
}

TEST_CASE("maximin selection spreads points more than a single random hypercube", "[calibration]") {
  auto min_dist = [](const std::vector<double>& p, int n, int d) {
    double m = 1e9;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        double s = 0;
        for (int k = 0; k < d; ++k) {
          const double t =
              p[static_cast<std::size_t>(i * d + k)] - p[static_cast<std::size_t>(j * d + k)];
          s += t * t;
        }
        m = std::min(m, s);
      }
    }
    return std::sqrt(m);
  };
  // Averaged over seeds: a single draw can be lucky.
  double one = 0, best = 0;
  for (std::uint64_t s = 1; s <= 10; ++s) {
    one += min_dist(latin_hypercube(20, 2, s, 1), 20, 2);
    best += min_dist(latin_hypercube(20, 2, s, 32), 20, 2);
  }
  CHECK(best > 1.3 * one);
}

TEST_CASE("Rng normals have unit variance", "[calibration]") {
  Rng rng(7);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    s += x;
    s2 += x * x;
  }
  // Standard error of the mean is 1/sqrt(n) = 0.0022 and of the variance sqrt(2/n) = 0.0032:
  // 5 sigma bounds.
  CHECK(std::abs(s / n) < 0.012);
  CHECK(std::abs(s2 / n - 1.0) < 0.016);
  CHECK(derive_seed(1, 0) != derive_seed(1, 1));
  CHECK(derive_seed(1, 5) == derive_seed(1, 5));
}
