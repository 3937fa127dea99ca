#pragma once
// The simulator a calibration fits: anything that maps a candidate parameter set and a seed
// to the features of the measurement (features.hpp). The analytic rig
// (synthetic_simulator.hpp) and the compiled scene (scene_simulator.hpp) are the two kinds.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "damprig/calibration/features.hpp"
#include "damprig/common/status.hpp"

namespace damprig::calibration {

/// Parameter values of one candidate, by name.
using ParameterValues = std::vector<std::pair<std::string, double>>;

/// Value of `name` in `values`, or `fallback` if it is not fitted.
double value_or(const ParameterValues& values, const std::string& name, double fallback);

/// One evaluation: the features in the simulator's order, or (status not ok) why the run
/// stopped, with no features.
struct Evaluation {
  std::vector<double> features;
  Status status;
};

/// A model of the rig that maps a candidate parameter set and a seed to features.
/// evaluate() is called concurrently from several threads: it must be safe to call at once
/// on one object, and deterministic in (values, seed).
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The features evaluate() returns, in order.
  virtual std::vector<FeatureKey> features() const = 0;
  /// One model run: features for `values` with the stochastic parts (initial packing, noise)
  /// drawn from `seed`. A run the model's policies stop returns its status (the calibration
  /// records it as a failed evaluation and carries on). Throws ConfigError for an unknown
  /// parameter.
  virtual Evaluation evaluate(const ParameterValues& values, std::uint64_t seed) const = 0;
  /// Which model / fidelity level produces the features, for the report.
  virtual std::string level() const = 0;
  /// One-line description, for the report.
  virtual std::string description() const = 0;
  /// What the runs depend on beyond the calibration's own settings (the scene, model and
  /// analysis files as read, with their overrides), as a digest; empty when nothing does. An
  /// evaluation log written under another one is not resumed: its runs are of another model.
  virtual std::string model_fingerprint() const { return {}; }
};

/// Draws `n_trials` runs of `sim` at `truth` (seeds derived from `seed`) and returns them as
/// measured features: the synthetic twin of a campaign. This is setup (the measurement a
/// calibration starts from), so a run that stops throws SimulationError with its status.
MeasuredData synthetic_measurement(const Simulator& sim, const ParameterValues& truth, int n_trials,
                                   std::uint64_t seed);

}  // namespace damprig::calibration
