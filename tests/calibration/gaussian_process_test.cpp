#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/calibration/design.hpp"
#include "damprig/calibration/gaussian_process.hpp"

using namespace damprig::calibration;

namespace {
double branin_like(double x, double y) {
  return std::sin(3.0 * x) + 0.5 * std::cos(5.0 * y) + x * y;
}
}  // namespace

TEST_CASE("GP interpolates a smooth 2-D function from 40 points", "[calibration]") {
  const int n = 40;
  const auto x = latin_hypercube(n, 2, 3);
  std::vector<double> y;
  for (int i = 0; i < n; ++i)
    y.push_back(
        branin_like(x[static_cast<std::size_t>(2 * i)], x[static_cast<std::size_t>(2 * i + 1)]));
  const auto gp = GaussianProcess::fit(x, 2, y);
  // Held-out points on a grid.
  std::vector<double> pts;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) {
      pts.push_back(0.05 + 0.1125 * i);
      pts.push_back(0.05 + 0.1125 * j);
    }
  }
  std::vector<double> m(81), v(81);
  gp.predict(pts, m, v);
  double max_err = 0, z2 = 0;
  for (int i = 0; i < 81; ++i) {
    const double err =
        m[static_cast<std::size_t>(i)] -
        branin_like(pts[static_cast<std::size_t>(2 * i)], pts[static_cast<std::size_t>(2 * i + 1)]);
    max_err = std::max(max_err, std::abs(err));
    z2 += err * err / std::max(v[static_cast<std::size_t>(i)], 1e-12);
  }
  // The function spans ~2.5; 40 space-filling points resolve it to a few per cent.
  CHECK(max_err < 0.05);
  // Deterministic data: the fitted nugget is negligible against the signal.
  CHECK(gp.hyper().noise_variance < 1e-3 * gp.hyper().signal_variance);
  // Calibrated uncertainty: mean squared z of order 1 (loose: GP variances are not exact).
  CHECK(z2 / 81 < 10.0);
}

TEST_CASE("GP estimates the simulator noise from replicates", "[calibration]") {
  Rng rng(11);
  const double sigma = 0.1;
  std::vector<double> x, y;
  const auto base = latin_hypercube(30, 1, 5);
  for (double u : base) {
    for (int r = 0; r < 4; ++r) {
      x.push_back(u);
      y.push_back(std::sin(4.0 * u) + sigma * rng.normal());
    }
  }
  const auto gp = GaussianProcess::fit(x, 1, y);
  // 90 within-point degrees of freedom give the variance to about +-15 % (1 sigma).
  CHECK(std::sqrt(gp.hyper().noise_variance) == Approx(sigma).epsilon(0.25));
  std::vector<double> pt{0.4}, m(1), v(1);
  gp.predict(pt, m, v);
  // 120 noisy runs average the noise down well below sigma.
  CHECK(std::abs(m[0] - std::sin(1.6)) < 0.05);
  CHECK(std::sqrt(v[0]) < sigma);
}
