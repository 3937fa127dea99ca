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
// The same contraction from each condition's features alone says where (which speed, which
// regime of the beads) a parameter is seen.
//
// Two levels (multi-fidelity). Given a cheap and an expensive simulator (e.g. the pendulum
// level and 2D DEM, which alone sees restitution), the design runs at the cheap level as
// above, and a nested subset of `high_initial_points` of it at the expensive level; every
// feature's emulator is then the two-level co-kriging of cokriging.hpp. Each refinement stage
// adds `high_batch_size` expensive points (the highest acquisition scores) and `batch_size`
// cheap ones (those first among them, so the design stays nested), until both budgets are
// spent or the intervals settle.
//
// Honesty checks at the joint MAP:
//  * information: the Fisher information g_j g_j^T / s_j^2 of each feature j (g_j the
//    emulator mean's gradient over the unit box), as a share of the total per parameter,
//    ranks the features and names the ones that carried the fit;
//  * model form: Q = sum_j z_j^2 of the standardised residuals against chi^2 with
//    n - d degrees of freedom (no check when n <= d). p < model_form_p (0.01) means the model cannot fit
//    the measurement at any parameter value: every parameter is then reported as
//    "model-form discrepancy" (not identified), with the worst residuals, instead of a
//    confident interval of the wrong model.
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
  // Two-level search (calibrate() given two simulators); max_evaluations is the cheap budget.
  int high_evaluations = 0;     ///< budget of expensive runs, >= 2 with two levels
  int high_initial_points = 0;  ///< nested expensive design points; 0 = 2 per parameter + 2
  int high_replicates = 2;      ///< seeds per expensive design point (estimates its scatter), >= 1
  int high_batch_size = 2;      ///< expensive points per refinement stage, >= 1
  /// Seeds of the expensive level run at the joint MAP once the search settles, to check the
  /// emulator where the posterior lies (kept out of the refinement budget so that there is
  /// room for them); -1 = high_replicates with two levels and 0 (no check) with one.
  int verify_replicates = -1;
  /// Expensive runs (one seed each) of the check beside the joint MAP, spread over the
  /// posterior's 90 % highest-density region (greedy maximin from the MAP): a response that
  /// changes within the region faster than the design resolves (a bed regime that holds
  /// only in a narrow band of friction) agrees with the emulator at the MAP and not there.
  /// Kept out of the refinement budget like the MAP's runs. 0 = the MAP alone.
  int verify_spread = 0;
  int verify_rounds = 3;        ///< checks at most; a failed one refines again, then re-checks
  double verify_p = 0.01;       ///< p-value of the check below which the emulator is wrong there
  double model_form_p = 0.01;   ///< p-value below which the fit is a model-form discrepancy
  /// A discrepancy marks every parameter "model-form discrepancy" (not identified). The
  /// structure identification keeps its verdicts and reports the check beside them: its
  /// family is known to be approximate, and the validation shows what it misses.
  bool model_form_overrides_verdicts = true;
};

/// Posterior summary of one parameter.
struct ParameterResult {
  std::string name;
  double lo = 0, hi = 0;  ///< prior box
  double estimate = 0;    ///< marginal posterior median (always inside the interval)
  double map = 0;         ///< this coordinate of the joint maximum a posteriori
  double mean = 0, median = 0, sd = 0;
  double ci_low = 0, ci_high = 0;  ///< equal-tailed credible interval of credible_mass
  double ci99_low = 0, ci99_high = 0;  ///< the equal-tailed 99 % interval, beside it
  double prior_sd = 0;             ///< (hi - lo) / sqrt(12)
  double contraction = 0;          ///< 1 - sd / prior_sd
  bool identifiable = false;       ///< contraction >= identifiable_contraction
  std::string verdict;             ///< "identified" | "weakly identified" | "not identified: ..."
  /// A parameter the data do not identify may still be bounded on one side, as friction is
  /// when every speed of a campaign leaves the bed stuck to the wall above some value: "below"
  /// when the 99 % interval leaves out at least a tenth of the prior at its low end and reaches
  /// the top tenth (the data say "more than bound_value"), "above" mirrored; empty otherwise.
  std::string bound;
  double bound_value = 0;  ///< ci99_low for "below", ci99_high for "above"
  /// Contraction from each condition's features alone (conditions in measured order).
  std::vector<std::pair<std::string, double>> contraction_by_condition;
  /// "identified from rpm200 (0.62); not at rpm600 (0.03)", or empty with one condition.
  std::string regimes;
};

/// How much one feature told the fit, at the joint MAP.
struct FeatureInformation {
  FeatureKey key;
  std::vector<double> share;  ///< per parameter: its Fisher information / the total, in [0, 1]
  double mean_share = 0;      ///< mean of `share` over the parameters
  bool carried = false;       ///< among the features that make up 80 % of the information
};

/// Whether the model can fit the measurement at all.
struct ModelFormCheck {
  double statistic = 0;  ///< Q = sum z_j^2 at the joint MAP
  int dof = 0;           ///< features - parameters
  bool checked = false;  ///< dof >= 1
  double p_value = 1;    ///< P(chi^2_dof >= Q)
  bool discrepancy = false;
  std::string message;  ///< the verdict, with the worst residuals when discrepant
};

/// Runs of one model level.
struct LevelSummary {
  std::string level;  ///< Simulator::level()
  int runs = 0, failed = 0;
  double run_time_s = 0;  ///< summed wall time of its runs (new and reused), s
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
  bool two_level = false;
  double rho = 1;  ///< scale of the cheap level in the two-level emulator
  std::vector<double> low_length_scales;  ///< of the cheap level's GP (two levels only)
};

/// The emulator checked against the model itself at the estimate: the posterior is only as
/// good as the emulator where its mass lies, and a few expensive runs there say whether it is.
struct EmulatorCheck {
  bool checked = false;        ///< a check ran (verify_replicates > 0 and the search settled)
  bool passed = true;          ///< the last check agreed (p >= verify_p)
  int rounds = 0;              ///< checks run; each failed one refined the fit again
  std::vector<double> theta;   ///< where the last check ran (the joint MAP)
  int runs = 0;                ///< successful runs of the last check at the MAP
  int spread_runs = 0;         ///< successful runs of the last check across the 90 % region
  double statistic = 0;        ///< sum over features of z^2, z = (runs' mean - emulator) / sd
  int dof = 0;                 ///< features x (1 + spread_runs)
  double p_value = 1;
  std::string worst;           ///< the feature with the largest |z|, with its numbers
  std::string message;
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
  std::vector<FeatureInformation> information;  ///< ranked, most informative first
  ModelFormCheck model_form;
  EmulatorCheck verification;
  std::vector<LevelSummary> levels;  ///< cheap first; one entry for a single-level fit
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
/// One or two levels: `levels` = {cheap, expensive}, both producing the same features, and
/// an evaluator that runs task.level on levels[task.level]. Throws as above, and ConfigError
/// when the levels' features differ or high_evaluations < 2.
CalibrationResult calibrate(const std::vector<const Simulator*>& levels,
                            const MeasuredData& measured, const CalibrationOptions& options,
                            BatchEvaluator& evaluator);

}  // namespace damprig::calibration
