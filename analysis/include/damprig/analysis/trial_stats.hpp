#pragma once
// Statistics over the repeated trials of one condition, and the reduction of a condition
// against a baseline condition.
//
// Trimmed mean (the procedure's "drop the maximum and the minimum, average the rest"): with
// n >= 3 values sorted, T = mean(x_(2) .. x_(n-1)); for n < 3 T is the plain mean and
// `trimmed` is false. Its standard error is taken as s_T / sqrt(k), s_T being the sample
// standard deviation (k - 1 denominator) of the k = n - 2 kept values; with fewer than 2 kept
// values it is NaN. (This ignores that trimming selects the values, so it is a scatter
// indicator, not an exact confidence bound.)
//
// Reduction of condition C against baseline B, in %: R = 100 (1 - T_C / T_B). Its uncertainty
// is first-order propagation of the two independent standard errors:
//   u_R = 100 (T_C / T_B) sqrt((u_C / T_C)^2 + (u_B / T_B)^2).
#include <cstddef>
#include <span>

namespace damprig::analysis {

/// Summary of one metric over the trials of a condition.
struct TrialStats {
  std::size_t n = 0;  ///< trials
  double mean = 0.0;
  double std = 0.0;  ///< sample standard deviation (n - 1); NaN for n < 2
  double median = 0.0;
  double min = 0.0;
  double max = 0.0;
  double trimmed_mean = 0.0;  ///< drop one max and one min (n >= 3), else the mean
  bool trimmed = false;       ///< whether trimming happened
  double trimmed_std = 0.0;   ///< sample std of the kept values; NaN for fewer than 2
  double trimmed_sem = 0.0;   ///< trimmed_std / sqrt(kept)
};

/// Statistics of the finite values of `values` (NaNs are ignored and not counted).
TrialStats trial_stats(std::span<const double> values);

/// Reduction in % of `condition` against `baseline` with its propagated uncertainty.
struct Reduction {
  double percent = 0.0;
  double uncertainty_percent = 0.0;
};

/// R from the trimmed means and their standard errors (formula in the header comment).
Reduction reduction_vs_baseline(const TrialStats& condition, const TrialStats& baseline) noexcept;

}  // namespace damprig::analysis
