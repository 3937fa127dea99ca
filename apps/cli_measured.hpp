#pragma once
// Measured inputs of calibrate and identify: damprig-features files, recordings and campaign
// manifests, reduced by the simulator's own analysis into its features.
#include <string>
#include <vector>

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

}  // namespace damprig::cli
