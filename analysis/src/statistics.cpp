#include "damprig/analysis/statistics.hpp"

#include <cmath>
#include <limits>

namespace damprig::analysis {
namespace {

constexpr std::size_t kBlock = 128;

// Pairwise reduction of f(x_i): sequential inside a block, a binary tree across blocks.
template <class F>
double pairwise(const double* x, std::size_t n, F f) noexcept {
  if (n <= kBlock) {
    // Four accumulators break the dependency chain; the tree above bounds the error.
    double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      a0 += f(x[i]);
      a1 += f(x[i + 1]);
      a2 += f(x[i + 2]);
      a3 += f(x[i + 3]);
    }
    for (; i < n; ++i) a0 += f(x[i]);
    return (a0 + a1) + (a2 + a3);
  }
  const std::size_t half = (n / 2 + kBlock - 1) / kBlock * kBlock;
  return pairwise(x, half, f) + pairwise(x + half, n - half, f);
}

}  // namespace

double pairwise_sum(std::span<const double> x) noexcept {
  return pairwise(x.data(), x.size(), [](double v) { return v; });
}

double sum_of_squares(std::span<const double> x) noexcept {
  return pairwise(x.data(), x.size(), [](double v) { return v * v; });
}

double sum_of_squared_deviations(std::span<const double> x, double c) noexcept {
  return pairwise(x.data(), x.size(), [c](double v) { return (v - c) * (v - c); });
}

double mean(std::span<const double> x) noexcept {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  return pairwise_sum(x) / static_cast<double>(x.size());
}

double rms(std::span<const double> x) noexcept {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(sum_of_squares(x) / static_cast<double>(x.size()));
}

Moments moments(std::span<const double> x) noexcept {
  Moments m;
  if (x.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan, nan, nan, nan};
  }
  const double n = static_cast<double>(x.size());
  m.mean = mean(x);
  m.rms = rms(x);
  const double c = m.mean;
  const double m2 = sum_of_squared_deviations(x, c) / n;
  const double m4 = pairwise(x.data(), x.size(),
                             [c](double v) {
                               const double d = (v - c) * (v - c);
                               return d * d;
                             }) /
                    n;
  double peak = 0.0;
  for (double v : x) peak = std::fmax(peak, std::fabs(v));
  m.std = std::sqrt(m2);
  m.peak = peak;
  m.crest = m.rms > 0 ? peak / m.rms : std::numeric_limits<double>::quiet_NaN();
  m.kurtosis = m2 > 0 ? m4 / (m2 * m2) : std::numeric_limits<double>::quiet_NaN();
  return m;
}

}  // namespace damprig::analysis
