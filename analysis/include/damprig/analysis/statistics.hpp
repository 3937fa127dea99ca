#pragma once
// Accurate sums and time-domain statistics of one channel. Sums are pairwise (blocks of
// 128 summed sequentially, blocks combined as a binary tree), so the rounding error grows
// as O(log n) eps instead of O(n) eps: over one hour at 5120 Hz (1.8e7 samples) the mean
// square of a 10 m/s^2 tone stays exact to ~1e-15 where a float32 running sum is 1.2 % low.
#include <cstddef>
#include <span>
#include <utility>

namespace damprig::analysis {

/// sum x_i, pairwise.
double pairwise_sum(std::span<const double> x) noexcept;
/// sum x_i^2, pairwise.
double sum_of_squares(std::span<const double> x) noexcept;
/// sum (x_i - c)^2, pairwise.
double sum_of_squared_deviations(std::span<const double> x, double c) noexcept;
/// Mean; NaN for an empty span.
double mean(std::span<const double> x) noexcept;
/// Root mean square sqrt(sum x^2 / n) (AC RMS when x has zero mean); NaN for an empty span.
double rms(std::span<const double> x) noexcept;

/// Shape statistics of one channel segment.
struct Moments {
  double mean = 0.0;      ///< sum x / n
  double rms = 0.0;       ///< sqrt(sum x^2 / n), including any mean
  double std = 0.0;       ///< population standard deviation sqrt(sum (x - mean)^2 / n)
  double peak = 0.0;      ///< max |x|
  double crest = 0.0;     ///< peak / rms
  double kurtosis = 0.0;  ///< m4 / m2^2 with central moments (3 for Gaussian, 1.5 for a sine)
};

/// Two-pass moments (mean first, then central sums) of x. NaN fields for an empty span.
Moments moments(std::span<const double> x) noexcept;

/// mean(x) and rms(x) from one pass, each bit-identical to its own call; NaN for empty x.
std::pair<double, double> mean_and_rms(std::span<const double> x) noexcept;

}  // namespace damprig::analysis
