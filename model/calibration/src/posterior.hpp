#pragma once
// The surrogate likelihood and its posterior summaries (grid or MCMC), shared by the
// calibrator's stages and its final report. Internal to the calibration library.
#include <cstdint>
#include <vector>

#include "damprig/calibration/calibrator.hpp"
#include <memory>

#include "damprig/calibration/cokriging.hpp"

namespace damprig::calibration::detail {

/// Measured feature in working space with its fixed variance terms.
struct Target {
  double ybar = 0;       ///< trial mean, working space
  double fixed_var = 0;  ///< se^2 + sigma_delta^2
};

/// Log density of the Student-t (nu > 0) or Gaussian (nu == 0) residual r with scale^2 = s2.
double log_residual_density(double r, double s2, double nu) noexcept;

/// Emulators of every matched feature plus the measured targets.
struct Surrogate {
  int d = 0;
  double nu = 4.0;
  std::vector<Target> targets;
  std::vector<std::shared_ptr<const TwoLevelGp>> gps;  ///< one per target

  /// Log likelihood at m points (row-major m x d, unit cube); optionally the acquisition
  /// score sum_j v_j / s_j^2 at each point.
  void log_likelihood(const std::vector<double>& points, std::vector<double>& out,
                      std::vector<double>* score = nullptr) const;
};

/// Weighted posterior sample: grid nodes with normalised weights, or MCMC draws.
struct PosteriorSample {
  int d = 0;
  std::vector<double> points;    ///< row-major, unit cube
  std::vector<double> weights;   ///< sum 1
  std::vector<double> log_post;  ///< log posterior (unnormalised) per point
  bool grid = false;
  int grid_points = 0;  ///< per axis when grid
  std::string method;
};

PosteriorSample grid_posterior(const Surrogate& s, int grid_points);
PosteriorSample mcmc_posterior(const Surrogate& s, int samples, std::vector<double> start,
                               std::uint64_t seed);

/// Marginal summaries in unit coordinates: mean, sd, median, [lo, hi] equal-tailed.
struct Marginal {
  double mean = 0, sd = 0, median = 0, lo = 0, hi = 0;
};
Marginal marginal(const PosteriorSample& p, int k, double mass);
/// Posterior correlation matrix.
std::vector<std::vector<double>> correlation(const PosteriorSample& p);
/// Index of the point with the largest log posterior.
std::size_t map_index(const PosteriorSample& p);

}  // namespace damprig::calibration::detail
