#pragma once
// Features are the named scalars a calibration matches: per operating condition (speed, fill)
// e.g. radial and axial RMS, gear-mesh band energies, ratios to the equivalent-mass baseline.
// Measured features come from repeated trials; the simulator interface returns the same
// names for one candidate parameter set and one seed.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace damprig::calibration {

/// Identifies one feature: the condition it belongs to and its name there.
struct FeatureKey {
  std::string condition;  ///< e.g. "rpm600"
  std::string name;       ///< e.g. "radial_rms", "gmf.h1.radial.ratio"
  bool operator==(const FeatureKey&) const = default;
  std::string label() const { return condition + "/" + name; }  ///< "rpm600/radial_rms"
};

/// One measured feature over the repeated trials of its condition.
/// With log_space the statistics are of ln(trial): the features are positive magnitudes
/// (RMS, band energy, ratios) whose scatter is multiplicative, so a fixed fractional
/// discrepancy becomes a fixed variance and the likelihood is symmetric in ratio.
struct MeasuredFeature {
  FeatureKey key;
  std::string unit;            ///< unit of the raw trials ("m/s^2", "1" for ratios)
  std::vector<double> trials;  ///< raw value per trial, in unit
  bool log_space = true;       ///< statistics below are of ln(trial)
  double mean = 0.0;           ///< trial mean in the working space
  double sd = 0.0;             ///< trial standard deviation (n - 1), working space
  double se = 0.0;             ///< standard error of the mean, sd / sqrt(n)
};

/// A measured file and its SHA-256, for provenance.
struct SourceFile {
  std::string path;
  std::string sha256;  ///< lower-case hex
};

/// Everything measured that a calibration uses.
struct MeasuredData {
  std::vector<MeasuredFeature> features;
  std::vector<SourceFile> sources;
};

/// Computes mean, sd and se of each feature from its trials. log_space is kept only where
/// every trial is > 0 (otherwise the feature is fitted linearly). Throws DataError for a
/// feature without trials or with a non-finite trial, or a repeated key.
void compute_statistics(MeasuredData& data, bool prefer_log_space = true);

/// Reads a measured-features file (docs/calibration-json.md, "Measured features"): the
/// trials of every feature, and the source files with their hashes. Statistics are computed.
/// Throws IoError (unreadable, not JSON) or DataError (format, missing fields).
MeasuredData read_measured_features(const std::filesystem::path& path);
/// True if `path` is a JSON file whose "format" is "damprig-features" (cheap sniff).
bool is_features_file(const std::filesystem::path& path);
/// Writes the same format. Throws IoError if the file cannot be written.
void write_measured_features(const std::filesystem::path& path, const MeasuredData& data);

/// Parameter values of one candidate, by name.
using ParameterValues = std::vector<std::pair<std::string, double>>;

/// Value of `name` in `values`, or `fallback` if it is not fitted.
double value_or(const ParameterValues& values, const std::string& name, double fallback);

/// A model of the rig that maps a candidate parameter set and a seed to features.
/// evaluate() is called concurrently from several threads: it must be safe to call at once
/// on one object, and deterministic in (values, seed).
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// The features evaluate() returns, in order.
  virtual std::vector<FeatureKey> features() const = 0;
  /// One model run: features for `values` with the stochastic parts (initial packing, noise)
  /// drawn from `seed`. Throws SimulationError when the run diverges (the calibration records
  /// it as a failed evaluation and carries on) or ConfigError for an unknown parameter.
  virtual std::vector<double> evaluate(const ParameterValues& values, std::uint64_t seed) const = 0;
  /// Which model / fidelity level produces the features, for the report.
  virtual std::string level() const = 0;
  /// One-line description, for the report.
  virtual std::string description() const = 0;
};

/// Draws `n_trials` runs of `sim` at `truth` (seeds derived from `seed`) and returns them as
/// measured features: the synthetic twin of a campaign. Throws what evaluate() throws.
MeasuredData synthetic_measurement(const Simulator& sim, const ParameterValues& truth, int n_trials,
                                   std::uint64_t seed);

}  // namespace damprig::calibration
