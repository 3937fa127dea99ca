#include "damprig/analysis/statistics.hpp"

#include <array>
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

// K pairwise reductions in one pass over x: quantity q is reduced with exactly the block and
// tree structure of pairwise(), so each result is bit-identical to its own pass; the pass
// reads memory once instead of K times (an hour's channel is 147 MB).
template <std::size_t K, class F>
std::array<double, K> pairwise_multi(const double* x, std::size_t n, F f) noexcept {
  std::array<double, K> out{};
  if (n <= kBlock) {
    std::array<double, K> a0{}, a1{}, a2{}, a3{};
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      const auto v0 = f(x[i]), v1 = f(x[i + 1]), v2 = f(x[i + 2]), v3 = f(x[i + 3]);
      for (std::size_t q = 0; q < K; ++q) {
        a0[q] += v0[q];
        a1[q] += v1[q];
        a2[q] += v2[q];
        a3[q] += v3[q];
      }
    }
    for (; i < n; ++i) {
      const auto v = f(x[i]);
      for (std::size_t q = 0; q < K; ++q) a0[q] += v[q];
    }
    for (std::size_t q = 0; q < K; ++q) out[q] = (a0[q] + a1[q]) + (a2[q] + a3[q]);
    return out;
  }
  const std::size_t half = (n / 2 + kBlock - 1) / kBlock * kBlock;
  const auto l = pairwise_multi<K>(x, half, f), r = pairwise_multi<K>(x + half, n - half, f);
  for (std::size_t q = 0; q < K; ++q) out[q] = l[q] + r[q];
  return out;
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

std::pair<double, double> mean_and_rms(std::span<const double> x) noexcept {
  if (x.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  const auto s = pairwise_multi<2>(x.data(), x.size(), [](double v) {
    return std::array<double, 2>{v, v * v};
  });
  const double n = static_cast<double>(x.size());
  return {s[0] / n, std::sqrt(s[1] / n)};
}

Moments moments(std::span<const double> x) noexcept {
  Moments m;
  if (x.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan, nan, nan, nan};
  }
  const double n = static_cast<double>(x.size());
  // Two passes instead of five, each sum bit-identical to mean(), rms(),
  // sum_of_squared_deviations() and the fourth-moment sum computed alone.
  double peak = 0.0;
  const auto s1 = pairwise_multi<2>(x.data(), x.size(), [&peak](double v) {
    peak = std::fmax(peak, std::fabs(v));
    return std::array<double, 2>{v, v * v};
  });
  m.mean = s1[0] / n;
  m.rms = std::sqrt(s1[1] / n);
  const double c = m.mean;
  const auto s2 = pairwise_multi<2>(x.data(), x.size(), [c](double v) {
    const double d = (v - c) * (v - c);
    return std::array<double, 2>{d, d * d};
  });
  const double m2 = s2[0] / n;
  const double m4 = s2[1] / n;
  m.std = std::sqrt(m2);
  m.peak = peak;
  m.crest = m.rms > 0 ? peak / m.rms : std::numeric_limits<double>::quiet_NaN();
  m.kurtosis = m2 > 0 ? m4 / (m2 * m2) : std::numeric_limits<double>::quiet_NaN();
  return m;
}

}  // namespace damprig::analysis
