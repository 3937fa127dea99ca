#pragma once
// Bayesian calibration of 1-6 parameters (bead contact values, or a rig's structural unknowns)
// against measured features.
//
// Likelihood. For each measured feature j (working space: ln of the value for positive
// features, see MeasuredFeature), with trial mean ybar_j and standard error se_j,
//   ybar_j - m_j(theta) ~ t_nu(0, s_j^2),  s_j^2 = se_j^2 + v_j(theta) + sigma_delta,j^2,
// where m_j, v_j are the emulator's mean and the variance of that mean (which carries the
// simulator's run-to-run scatter through the GP nugget: at a point run k times it is about
// sigma_sim^2 / k), and sigma_delta,j = ln(1 + discrepancy_fraction) in log space (a fixed
// fraction of the feature) or discrepancy_fraction |ybar_j| for linear features. nu = 4 by
// default (5 trials cannot pin a variance; Wood 2010 synthetic likelihood); nu = 0 is Gaussian.
// The prior is uniform on the parameter box; log posterior = sum_j log t + const.
//
// Search. A maximin Latin hypercube of `initial_points`, each run `initial_replicates` times
// with distinct seeds; one GP per feature (gaussian_process.hpp); then stages of
// `batch_size` new points drawn from the current surrogate posterior and chosen greedily for
// the largest posterior-weighted emulator variance sum_j v_j / s_j^2 (an integrated-variance
// criterion: new runs go where the posterior sits and the emulator is least sure), until
// `max_evaluations` or until every 90 % interval moves by less than `stop_change` of its
// width in two successive stages.
//
// Posterior on the surrogate: a grid (1-2 parameters) or adaptive Metropolis MCMC (3-6).
// Identifiability: contraction c = 1 - sd_post / sd_prior per parameter (prior sd =
// width / sqrt 12); c < identifiable_contraction (default 0.3) reports "not identified".
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "damprig/calibration/evaluation_log.hpp"
#include "damprig/calibration/evaluator.hpp"
#include "damprig/calibration/parameter.hpp"
#include "damprig/calibration/simulator.hpp"

namespace damprig::calibration {

/// Noise model of the likelihood.
struct LikelihoodOptions {
  double discrepancy_fraction = 0.05;  ///< model discrepancy as a fraction of the feature, >= 0
  double student_dof = 4.0;            ///< nu of the Student-t; 0 = Gaussian
};

/// Progress of a running calibration, for a progress line.
struct CalibrationProgress {
  int done = 0;                      ///< evaluations finished (reused ones included)
  int planned = 0;                   ///< the budget (max_evaluations)
  int stage = 0;                     ///< 0 = initial design, then refinement stages
  double best_log_likelihood = 0.0;  ///< best direct (emulator-free) log likelihood so far
  std::vector<double> best_theta;    ///< where it was found
  double elapsed_s = 0.0;
  double remaining_s = -1.0;  ///< estimate from the mean run time; < 0 unknown
};

/// Everything that steers the search.
struct CalibrationOptions {
  std::vector<ParameterSpec> parameters;
  LikelihoodOptions likelihood;
  int initial_points = 0;      ///< Latin-hypercube points; 0 = 15 per parameter
  int initial_replicates = 2;  ///< seeds per initial point (estimates run-to-run scatter), >= 1
  int batch_size = 10;         ///< new points per refinement stage, >= 1
  int max_evaluations = 150;   ///< budget, reused log records included
  double stop_change = 0.1;    ///< stop when every 90 % interval moves less than this x width
  int grid_points = 81;        ///< per axis of the 1-2 parameter posterior grid, >= 11
  int mcmc_samples = 20000;    ///< kept samples of the 3-4 parameter MCMC
  double credible_mass = 0.9;  ///< of the equal-tailed intervals, in (0, 1)
  double identifiable_contraction = 0.3;
  std::uint64_t seed = 1;                         ///< design, per-evaluation seeds and MCMC
  std::optional<std::filesystem::path> log_path;  ///< JSON-lines evaluation log
  bool resume = false;                            ///< reuse the log's evaluations
  int stop_after_new = -1;  ///< testing aid: stop once this many new runs finished (< 0 never)
  std::function<void(const CalibrationProgress&)> progress;  ///< called after every run
};

/// Posterior summary of one parameter.
struct ParameterResult {
  std::string name;
  double lo = 0, hi = 0;  ///< prior box
  double estimate = 0;    ///< marginal posterior median (always inside the interval)
  double map = 0;         ///< this coordinate of the joint maximum a posteriori
  double mean = 0, median = 0, sd = 0;
  double ci_low = 0, ci_high = 0;  ///< equal-tailed credible interval of credible_mass
  double prior_sd = 0;             ///< (hi - lo) / sqrt(12)
  double contraction = 0;          ///< 1 - sd / prior_sd
  bool identifiable = false;       ///< contraction >= identifiable_contraction
  std::string verdict;             ///< "identified" | "weakly identified" | "not identified: ..."
};

/// Fit of one feature at the joint maximum a posteriori.
struct FeatureResidual {
  FeatureKey key;
  std::string unit;
  bool log_space = true;
  double measured = 0;      ///< exp(trial mean of ln) for log features, else the trial mean
  double measured_sd = 0;   ///< trial sd in unit (measured * sd of ln for log features)
  double simulated = 0;     ///< emulator mean at the joint MAP, same convention
  double simulated_sd = 0;  ///< emulator sd of that mean plus run-to-run sd, in unit
  double residual = 0;      ///< (ybar - m) in working space
  double z = 0;             ///< residual / s_j
};

/// Whether a condition's features respond to the parameters at all.
struct ConditionVerdict {
  std::string condition;
  double sensitivity = 0;    ///< max over its features of (range of m_j over the box) / s_j
  bool informative = false;  ///< sensitivity >= 1: the parameters move a feature by > 1 sd
};

/// Log posterior over the first two parameters (others at the joint MAP), for plots.
struct Landscape {
  std::string x_name, y_name;
  std::vector<double> x, y;                ///< grid coordinates, physical
  std::vector<std::vector<double>> value;  ///< value[i][j] at (x[j], y[i]); max 0
};

/// Emulator of one feature.
struct EmulatorSummary {
  FeatureKey key;
  std::vector<double> length_scales;  ///< in units of each parameter's prior width
  double signal_sd = 0;
  double noise_sd = 0;  ///< run-to-run scatter of the simulator, working space
};

/// What a calibration returns.
struct CalibrationResult {
  bool complete = false;  ///< false when stopped by stop_after_new (no posterior then)
  std::vector<ParameterResult> parameters;
  std::vector<std::vector<double>> correlation;  ///< posterior correlation matrix
  std::vector<FeatureResidual> features;
  std::vector<ConditionVerdict> conditions;
  Landscape landscape;
  std::vector<EmulatorSummary> emulators;
  std::vector<EvaluationRecord> evaluations;  ///< ordered by id
  int evaluations_new = 0, evaluations_reused = 0, evaluations_failed = 0;
  int stages = 0;
  std::string posterior_method;  ///< "grid 81x81" | "mcmc 20000"
  std::string evaluator;         ///< BatchEvaluator::describe()
  double wall_time_s = 0;
};

/// The fingerprint a log header carries: parameters, bounds, features, search settings.
std::string calibration_fingerprint(const CalibrationOptions& options,
                                    const std::vector<FeatureKey>& features);

/// Runs the calibration. Measured features are matched to the simulator's by key; simulator
/// features that were not measured are ignored. Throws ConfigError (bad options, no measured
/// feature the simulator produces, a log for another problem), IoError (log), DataError
/// (too many failed runs to fit an emulator).
CalibrationResult calibrate(const Simulator& sim, const MeasuredData& measured,
                            const CalibrationOptions& options, BatchEvaluator& evaluator);

}  // namespace damprig::calibration
