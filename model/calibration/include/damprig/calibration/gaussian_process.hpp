#pragma once
// Gaussian-process emulator of one simulator feature over the unit parameter cube.
// clang-format off
//   y(x) = m + f(x) + eps,   f ~ GP(0, k),   eps ~ N(0, sigma_n^2)  (simulator run-to-run noise)
//   k(x, x') = sigma_f^2 (1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r),
//   r^2 = sum_k ((x_k - x'_k) / l_k)^2                                  (Matern 5/2, ARD)
// clang-format on
// Replicated inputs are pooled exactly: a point seen n_i times enters with its mean and
// noise sigma_n^2 / n_i, and the within-point scatter enters the marginal likelihood, so the
// nugget sigma_n^2 is estimated from replicates and from the misfit together.
// Hyper-parameters (l_k, sigma_f^2, sigma_n^2) maximise the log marginal likelihood plus
// weak log-normal priors on the length scales (Nelder-Mead from several starts, in logs).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace damprig::calibration {

/// Fitted hyper-parameters, in the units of the data passed to fit().
struct GpHyperParameters {
  std::vector<double> length_scales;  ///< l_k, in unit-cube coordinates, one per input
  double signal_variance = 1.0;       ///< sigma_f^2, (unit of y)^2
  double noise_variance = 0.0;        ///< sigma_n^2 of one run, (unit of y)^2
  double mean = 0.0;                  ///< constant mean m, unit of y
  double log_marginal_likelihood = 0.0;  ///< of the standardised data, priors included
  /// The same in the units of y (the standardisation's Jacobian removed), so that fits to
  /// differently shifted or scaled data compare: what the two-level fit maximises over rho.
  double log_likelihood_y = 0.0;
};

/// A fitted emulator. Cheap to copy-construct from a fit; predictions are const and
/// thread-safe.
class GaussianProcess {
 public:
  GaussianProcess();
  ~GaussianProcess();
  GaussianProcess(GaussianProcess&&) noexcept;
  GaussianProcess& operator=(GaussianProcess&&) noexcept;

  /// Fits to n observations: `x` row-major n x d in [0, 1]^d, `y` n finite values.
  /// Precondition: n >= 2, y.size() == n, d >= 1.
  static GaussianProcess fit(std::span<const double> x, int d, std::span<const double> y);

  int dimension() const noexcept;
  const GpHyperParameters& hyper() const noexcept;

  /// Posterior mean of the latent f + m at `m` points (row-major m x d) and the variance of
  /// that mean (without the nugget), written to `mean` and `variance` (size m each).
  void predict(std::span<const double> points, std::span<double> mean,
               std::span<double> variance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace damprig::calibration
