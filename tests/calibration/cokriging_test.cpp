#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/calibration/cokriging.hpp"
#include "damprig/calibration/design.hpp"

using namespace damprig::calibration;

namespace {
// Forrester, Sobester and Keane (2007), the standard two-level test: the cheap function is a
// scaled, tilted and shifted copy of the expensive one, so rho = 2 and delta is linear.
double forrester_hi(double x) { return std::pow(6 * x - 2, 2) * std::sin(12 * x - 4); }
double forrester_lo(double x) { return 0.5 * forrester_hi(x) + 10 * (x - 0.5) - 5; }

double max_error(const auto& emulator, double (*truth)(double)) {
  std::vector<double> pts;
  for (int i = 0; i <= 100; ++i) pts.push_back(i / 100.0);
  std::vector<double> m(pts.size()), v(pts.size());
  emulator.predict(pts, m, v);
  double e = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) e = std::max(e, std::abs(m[i] - truth(pts[i])));
  return e;
}
}  // namespace

TEST_CASE("Two-level emulator recovers Forrester's function from 5 expensive runs",
          "[calibration][cokriging]") {
  std::vector<double> x_lo, y_lo, x_hi, y_hi;
  for (int i = 0; i <= 10; ++i) {
    x_lo.push_back(i / 10.0);
    y_lo.push_back(forrester_lo(i / 10.0));
  }
  // Five nested points: with four (0, 0.4, 0.6, 1) the likelihood cannot tell rho = 1 from 2
  // (it picks 0.96), a limit of any maximum-likelihood rho from so few runs.
  for (double x : {0.0, 0.3, 0.5, 0.7, 1.0}) {
    x_hi.push_back(x);
    y_hi.push_back(forrester_hi(x));
  }
  const auto two = TwoLevelGp::fit(x_lo, y_lo, x_hi, y_hi, 1);
  REQUIRE(two.two_level());
  // delta = -20 (x - 0.5) + 10 is smooth, so the likelihood finds the true scale.
  CHECK(two.rho() == Approx(2.0).margin(0.05));
  const auto hi_only = TwoLevelGp::single(GaussianProcess::fit(x_hi, 1, y_hi));
  const double e_two = max_error(two, forrester_hi);
  const double e_one = max_error(hi_only, forrester_hi);
  // The function spans -6 .. 16 on [0, 1]; five points alone miss its dip near x = 0.75.
  CHECK(e_one > 3.0);
  CHECK(e_two < 1.0);
  CHECK(e_two < e_one / 10.0);
  // Exact at the expensive points, and honest about its uncertainty between them.
  std::vector<double> m(1), v(1);
  two.predict(std::vector<double>{0.3}, m, v);
  CHECK(m[0] == Approx(forrester_hi(0.3)).margin(1e-3));
}

TEST_CASE("Two-level emulator: a cheap level blind to a direction leaves it to delta",
          "[calibration][cokriging]") {
  // The cheap model sees x0 only (as the pendulum sees friction, not restitution); the
  // expensive one adds a smooth dependence on x1. Ten expensive runs resolve it.
  auto hi = [](double a, double b) { return std::sin(3 * a) + 0.8 * b * b; };
  auto lo = [](double a, double) { return std::sin(3 * a); };
  const auto x_lo = latin_hypercube(30, 2, 7);
  std::vector<double> y_lo, x_hi, y_hi;
  for (std::size_t i = 0; i < 30; ++i) y_lo.push_back(lo(x_lo[2 * i], x_lo[2 * i + 1]));
  for (std::size_t i = 0; i < 30; i += 3) {  // a nested subset of ten
    x_hi.push_back(x_lo[2 * i]);
    x_hi.push_back(x_lo[2 * i + 1]);
    y_hi.push_back(hi(x_lo[2 * i], x_lo[2 * i + 1]));
  }
  const auto two = TwoLevelGp::fit(x_lo, y_lo, x_hi, y_hi, 2);
  CHECK(two.rho() == Approx(1.0).margin(0.1));
  double e = 0, z2 = 0;
  int n = 0;
  for (int i = 0; i < 11; ++i) {
    for (int j = 0; j < 11; ++j) {
      const std::vector<double> p{i / 10.0, j / 10.0};
      std::vector<double> m(1), v(1);
      two.predict(p, m, v);
      const double err = m[0] - hi(p[0], p[1]);
      e = std::max(e, std::abs(err));
      z2 += err * err / (v[0] + 1e-12);
      ++n;
    }
  }
  CHECK(e < 0.05);  // of a 1.8 range
  CHECK(z2 / n < 25.0);  // the variance is of the right order, not vanishing
}
