#pragma once
// Simulators that can also turn a measured recording into their features (the rig simulator:
// the same analysis profile on measured and simulated SignalBlocks) implement this
// interface, so `damprig calibrate --measured` accepts recordings and campaigns.
#include <string>
#include <utility>
#include <vector>

#include "damprig/calibration/features.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::calibration {

/// Feature extraction from a recording, identical to what the simulator does to its output.
class RecordingFeatureSource {
 public:
  virtual ~RecordingFeatureSource() = default;
  /// (condition id, features of that condition in Simulator::features() order restricted to
  /// the condition, with their names). Throws DataError when the recording cannot be analysed
  /// or its operating point matches no condition of the simulator.
  virtual std::pair<std::string, std::vector<std::pair<std::string, double>>> features_of(
      Recording recording, const std::string& label) const = 0;
};

}  // namespace damprig::calibration
