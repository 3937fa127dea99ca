#pragma once
// Measured inputs of calibrate and identify: damprig-features files, recordings and campaign
// manifests, reduced by the simulator's own analysis into its features.
#include <string>
#include <vector>

#include "damprig/analysis/frf.hpp"
#include "damprig/calibration/features.hpp"
#include "damprig/calibration/simulator.hpp"

namespace damprig::cli {

/// Reads every path: a damprig-features JSON as it is (unless refuse_features_files), a
/// campaign manifest as its trial files, a recording through the simulator's
/// RecordingFeatureSource. Statistics are computed. Throws ConfigError, IoError, DataError.
calibration::MeasuredData load_measured(const std::vector<std::string>& paths,
                                        const calibration::Simulator& sim,
                                        bool refuse_features_files = false);

/// The operating speed of every recording behind `paths` (campaign manifests expanded), in rpm.
std::vector<double> measured_speeds(const std::vector<std::string>& paths);

/// Where a hammer test's FRF comes from: an FRF file (.csv, or .uff/.unv holding dataset 58
/// FRFs), or a recording with a force channel estimated with `spec`.
struct FrfInput {
  std::string path;
  /// Channel name; empty = the one channel in N. A UFF FRF file: the reference DOF
  /// ("n1_+y") or axis letter; empty = any.
  std::string force_channel;
  /// Channel name or axis letter; empty = the vertical axis. A UFF FRF file: the response DOF
  /// ("n7_+y", uff_dof_name) or axis letter; empty = the file's one FRF.
  std::string response_channel;
  double record_s = 0.8;         ///< impacts: record per hit, s (sets spec.record_samples)
  analysis::FrfSpec spec;
};

/// Reads or estimates the FRF. A .uff/.unv file with FRFs (function type 4) gives the one
/// chosen by the DOFs, in (m/s^2)/N along +axis, with the coherence of the same DOFs when the
/// file has it (docs/file-format.md "UFF dataset 58"); one with time histories and no FRF is
/// a recording. Throws DataError naming the file (no force channel, two candidates, a response
/// channel not found; for UFF: no FRF, several that match, units other than acceleration per
/// N, frequencies that do not increase), IoError, ConfigError.
analysis::FrequencyResponse load_frf(const FrfInput& input);

}  // namespace damprig::cli
