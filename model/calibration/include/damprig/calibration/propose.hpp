#pragma once
// What to measure next: given a fit (estimate and posterior covariance), which candidate
// operating point's recording would shrink the intervals most. For each candidate condition
// the simulator runs at the estimate and at +-step along each parameter (the same seeds at
// every point, so the run-to-run scatter that repeats cancels in the differences), giving the
// features' gradients g_j (each component's square less the variance of its estimate across
// the seeds, so that noise is not counted as information) and their run-to-run sd sigma_j. A campaign of n trials there adds the
// Fisher information F = sum_j g_j g_j^T / s_j^2, s_j^2 = sigma_j^2 / n + sigma_delta,j^2
// (the fit's discrepancy), and the linearised posterior covariance becomes
// (Sigma^-1 + F)^-1. The expected shrinkage of parameter k is 1 - sqrt(Sigma'_kk / Sigma_kk).
// It is an expectation from a linearisation at the estimate, not a promise: where the
// features bend sharply (a regime boundary) the gradient is an average over +-step.
#include <cstdint>
#include <string>
#include <vector>

#include "damprig/calibration/evaluator.hpp"
#include "damprig/calibration/parameter.hpp"
#include "damprig/calibration/simulator.hpp"

namespace damprig::calibration {

/// The fit a proposal starts from.
struct CurrentFit {
  std::vector<ParameterSpec> parameters;  ///< names and prior boxes
  std::vector<double> estimate;           ///< physical units
  std::vector<double> sd;                 ///< posterior sd, physical units, > 0
  std::vector<std::vector<double>> correlation;  ///< posterior correlation (identity if empty)
  double discrepancy_fraction = 0.05;            ///< of the fit's likelihood
};

struct ProposalOptions {
  int trials = 5;             ///< trials the new campaign would record per condition, >= 1
  int replicates = 3;         ///< seeds per design point (estimates sigma_j), >= 2
  double step = 0.1;          ///< finite-difference step, fraction of the prior width, in (0, 0.5]
  std::uint64_t seed = 1;
};

/// One candidate operating point.
struct Proposal {
  std::string condition;           ///< the simulator's condition id ("rpm300")
  std::vector<double> shrinkage;   ///< per parameter, expected 1 - sd_new / sd_now, in [0, 1)
  double mean_shrinkage = 0;       ///< over the parameters
  std::string best_feature;        ///< the feature that adds the most information
  int failed_runs = 0;  ///< runs the model's policies stopped, plus features left out (<= 0)
};

/// Ranks the conditions of `sim` (most mean shrinkage first). `evaluator` runs `sim`.
/// Throws ConfigError (inconsistent fit), DataError (too many failed runs to estimate a
/// gradient at some condition).
std::vector<Proposal> propose_conditions(const Simulator& sim, const CurrentFit& fit,
                                         const ProposalOptions& options,
                                         BatchEvaluator& evaluator);

}  // namespace damprig::calibration
