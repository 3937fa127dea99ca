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

}  // namespace damprig::calibration
