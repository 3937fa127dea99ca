#pragma once
// Two-level (multi-fidelity) emulator of one feature: many runs of a cheap model level plus a
// few of the expensive level the parameter needs, in the autoregressive form of Kennedy and
// O'Hagan (2000), fitted recursively as Le Gratiet (2013) does:
// clang-format off
//   y_hi(x) = rho * f_lo(x) + delta(x),    f_lo ~ GP fitted to the cheap runs,
//                                           delta ~ GP (its own mean, length scales, nugget)
// clang-format on
// f_lo is replaced by its posterior mean m_lo at the expensive points, which is exact for the
// mean when the expensive design is nested in the cheap one (the calibration's is), and rho
// maximises the likelihood of the expensive runs given m_lo (a shift of y_hi, so the
// likelihood in y_hi units compares across rho; golden-section search on [-4, 4] after a
// coarse scan). Prediction: mean rho m_lo + m_delta, variance rho^2 v_lo + v_delta.
// A feature the cheap level does not see at all (restitution at the pendulum level) is then
// carried by delta alone, and one the cheap level sees well needs few expensive runs.
#include <optional>
#include <span>

#include "damprig/calibration/gaussian_process.hpp"

namespace damprig::calibration {

class TwoLevelGp {
 public:
  /// One level only: predictions are `gp`'s.
  static TwoLevelGp single(GaussianProcess gp);
  /// Fits the cheap level to (x_lo, y_lo) and the discrepancy to (x_hi, y_hi); points are
  /// row-major n x d in [0, 1]^d, replicates allowed. Precondition: >= 2 points per level.
  static TwoLevelGp fit(std::span<const double> x_lo, std::span<const double> y_lo,
                        std::span<const double> x_hi, std::span<const double> y_hi, int d);

  bool two_level() const noexcept { return delta_.has_value(); }
  double rho() const noexcept { return rho_; }
  const GaussianProcess& low() const noexcept { return low_; }
  /// The discrepancy GP; precondition two_level().
  const GaussianProcess& delta() const noexcept { return *delta_; }
  /// Run-to-run variance of one run of the top level (its nugget), y units^2.
  double noise_variance() const noexcept;

  /// Mean and variance of the top level's mean response at m points (row-major m x d).
  void predict(std::span<const double> points, std::span<double> mean,
               std::span<double> variance) const;

 private:
  GaussianProcess low_;
  std::optional<GaussianProcess> delta_;
  double rho_ = 1.0;
};

}  // namespace damprig::calibration
