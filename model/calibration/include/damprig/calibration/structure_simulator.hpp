#pragma once
// Identification of a rig's structure and excitation from its baseline recordings: the
// scene's [[identify.unknowns]] (bearing and isolator stiffness, clearance, damping,
// transmission-error harmonics, eccentricity, ...) become the parameters of the same
// Bayesian calibration that fits the beads, and the simulator runs the gear model with its
// baseline (equivalent-mass) damper at every measured speed through the analysis profile.
// Damper recordings are refused: the structure must be known before the beads are fitted.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/simulator.hpp"
#include "damprig/common/config.hpp"
#include "damprig/gear/scene_spec.hpp"

namespace damprig::calibration {

/// What the structure simulator runs.
struct StructureSimulatorOptions {
  std::vector<double> rpms;           ///< one condition per speed, "rpm<value>"
  std::vector<std::string> fitted;    ///< names of [[identify.unknowns]] to fit
  std::vector<std::string> features;  ///< analysis metrics; default radial RMS and GMF bands
  double duration_s = 2.0;            ///< recorded per run (the scene's settle before it)
  std::string profile = "builtin:chung2023";  ///< analysis profile file, or the built-in
  std::vector<std::string> profile_set;       ///< overrides of the profile
  /// Hammer-test features: |H| of the linearised FRF at the sensor point of the stopped rig
  /// (no load) at these frequencies, condition "frf"; empty = none.
  std::vector<double> frf_frequency_hz;
  bool frf_vertical = true;  ///< force and response along the sensor's vertical (else x)
};

/// The feature name of |H| at frequency f: "accelerance.<y|x>.<f>hz".
std::string frf_feature_name(bool vertical, double frequency_hz);

/// A gear-model run per speed with the unknowns set, reduced by the analysis profile, and
/// the linearised FRF when hammer-test features are asked for.
class StructureSimulator final : public Simulator, public RecordingFeatureSource {
 public:
  /// Throws ConfigError: an unknown fitted name (listing the scene's unknowns), a key that is
  /// not a number of the scene, a scene whose damper is not a baseline, an invalid profile.
  StructureSimulator(ConfigDocument scene, StructureSimulatorOptions options);
  ~StructureSimulator() override;

  std::vector<FeatureKey> features() const override;
  Evaluation evaluate(const ParameterValues& values, std::uint64_t seed) const override;
  std::string level() const override { return "gear model, baseline damper"; }
  std::string description() const override;
  /// Refuses a particle-damper recording (DataError naming the file), and one at a speed
  /// that is no condition.
  TrialMetrics trial_metrics(Recording recording, const std::string& label) const override;
  bool ratio_to_baseline() const override { return false; }

  /// The priors of the fitted unknowns, in the order of options.fitted.
  const std::vector<ParameterSpec>& parameters() const noexcept { return params_; }
  const std::vector<gear::UnknownSpec>& unknowns() const noexcept { return unknowns_; }
  /// The scene document with `values` written into their keys.
  ConfigDocument scene_with(const ParameterValues& values) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<ParameterSpec> params_;
  std::vector<gear::UnknownSpec> unknowns_;
};

/// Speeds of a set of recordings' operating points (rounded to 0.1 rpm), ascending.
std::vector<double> distinct_speeds(const std::vector<double>& rpms);

/// Writes the scene with every identified unknown set to its estimate (the others keep the
/// scene's values), preceded by a comment block with the source, each estimate, interval and
/// verdict. Throws IoError.
void write_identified_scene(const StructureSimulator& sim, const CalibrationResult& result,
                            const std::filesystem::path& out, const std::string& provenance);

}  // namespace damprig::calibration
