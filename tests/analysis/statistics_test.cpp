#include "damprig/analysis/statistics.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>
#include "damprig/common/numbers.hpp"

using namespace damprig::analysis;

namespace {
}

TEST_CASE("statistics: RMS of a sum of sines over whole periods") {
  const double fs = 5120;
  const std::size_t n = 51200;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    x[i] = 3 * std::sin(2 * kPi * 310 * t) + 1.5 * std::sin(2 * kPi * 620 * t + 0.3) +
           0.2 * std::cos(2 * kPi * 17 * t);
  }
  // Integer periods in 10 s: sum a_i^2 / 2 exactly; 1e-12 is rounding of 51200 terms.
  CHECK(rms(x) == Approx(std::sqrt((9 + 2.25 + 0.04) / 2)).epsilon(1e-12));
  const auto m = moments(x);
  CHECK(std::abs(m.mean) < 1e-12);
}

TEST_CASE("statistics: moments of a sine and of Gaussian noise") {
  const std::size_t n = 100000;
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i)
    s[i] = 2 * std::sin(2 * kPi * static_cast<double>(i % 1000) / 1000.0);
  const auto m = moments(s);
  // Exact for whole periods: crest sqrt(2), kurtosis 3/2; 1e-9 for 1e5-term sums.
  CHECK(m.crest == Approx(std::sqrt(2.0)).epsilon(1e-9));
  CHECK(m.kurtosis == Approx(1.5).epsilon(1e-9));
  CHECK(m.peak == Approx(2.0).epsilon(1e-12));

  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(1.0, 2.0);
  std::vector<double> x(n);
  for (auto& v : x) v = g(rng);
  const auto q = moments(x);
  // Sample kurtosis of 1e5 Gaussian values has std sqrt(24/n) = 0.0155; 0.08 is 5 sigma.
  CHECK(q.kurtosis == Approx(3.0).margin(0.08));
  CHECK(q.std == Approx(2.0).epsilon(0.02));  // std error 0.22 %, bound ~9 sigma
}

TEST_CASE("statistics: one hour of a 10 m/s^2 tone has no accumulation drift") {
  const std::size_t n = 3600 * 5120;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = 10.0 * std::sin(2 * kPi * static_cast<double>(i % 1024) / 1024.0);
  // A float32 running sum is 1.2 % low here; pairwise float64 is exact to ~1e-15.
  CHECK(rms(x) == Approx(10.0 / std::sqrt(2.0)).epsilon(1e-13));
  float naive = 0;
  for (double v : x) naive += static_cast<float>(v * v);
  CHECK(std::sqrt(naive / static_cast<float>(n)) < 0.999 * 10.0 / std::sqrt(2.0));
}
