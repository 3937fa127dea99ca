#pragma once
// RESULT.json of `damprig calibrate` (schema: docs/calibration-json.md). The HTML report reads
// parameters[{name, estimate, ci_low, ci_high, identifiable}], correlation,
// landscape{x_name, y_name, x[], y[], value[][]}, features[{condition, name, measured,
// measured_sd, simulated}] and model_level.
#include <string>
#include <vector>

#include "damprig/calibration/calibrator.hpp"

namespace damprig::calibration {

/// Provenance and context written beside the numbers.
struct ResultContext {
  std::string scene_path;
  std::string scene_sha256;
  std::string model_level;                 ///< level the features were simulated at
  std::vector<std::string> level_reasons;  ///< why (selector rules or "--level override")
  std::string evaluation_log;              ///< path of the JSON-lines log, if any
  std::string software_version;
  std::string git_hash;
  std::string command_line;
  std::string calibrated_scene;     ///< path of the calibrated scene written, if any
  bool include_evaluations = true;  ///< inline every evaluation (else only the log path)
};

/// The result as JSON text (indent < 0: one line).
std::string result_to_json(const CalibrationResult& result, const CalibrationOptions& options,
                           const MeasuredData& measured, const ResultContext& context,
                           int indent = 2);

}  // namespace damprig::calibration
