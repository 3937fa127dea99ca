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

/// The metrics of one measured trial, before they become features.
struct TrialMetrics {
  std::string label;      ///< file name, for messages
  std::string condition;  ///< condition id of the simulator (matched by operating point)
  bool baseline = false;  ///< an equivalent-mass (locked bed) trial rather than a damper one
  int trial = 0;          ///< trial number from the metadata (pairs damper and baseline trials)
  std::vector<std::pair<std::string, double>> values;  ///< metric name -> value
};

/// Feature extraction from a recording, identical to what the simulator does to its output.
class RecordingFeatureSource {
 public:
  virtual ~RecordingFeatureSource() = default;
  /// Analyses one recording with the simulator's profile. Throws DataError when the
  /// recording cannot be analysed or its operating point matches no condition.
  virtual TrialMetrics trial_metrics(Recording recording, const std::string& label) const = 0;
  /// True when the features are damper / baseline ratios (then every damper trial needs a
  /// baseline trial of the same condition and trial number).
  virtual bool ratio_to_baseline() const = 0;
};

/// Turns measured trials into the features a simulator with `ratio_to_baseline` returns:
/// per condition the damper trials' metrics, or their ratios to the baseline trial of the
/// same number ("<metric>.ratio"; pairing by trial keeps both trials' scatter in the
/// statistics). Statistics are computed. Throws DataError naming the condition when a
/// condition has no damper trials, or, for ratios, a damper trial has no baseline partner.
MeasuredData assemble_measured(const std::vector<TrialMetrics>& trials, bool ratio_to_baseline);

}  // namespace damprig::calibration
