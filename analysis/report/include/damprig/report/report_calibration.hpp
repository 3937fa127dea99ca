#pragma once
// The part of a calibration result (RESULT.json) that the HTML report reads. The schema is
// documented in docs/report.md; other keys of the file are ignored, so the calibration engine
// may write more than this.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace damprig::report {

/// One fitted parameter.
struct CalibratedParameter {
  std::string name;       ///< e.g. "restitution", "friction"
  std::string unit;       ///< "" for dimensionless
  double estimate = 0.0;  ///< point estimate (posterior median, MAP or optimum)
  double ci_low = 0.0;    ///< lower end of the credible (or confidence) interval
  double ci_high = 0.0;   ///< upper end
  bool identifiable = true;
  std::string verdict;  ///< the engine's verdict sentence, "" if absent
  std::string regimes;  ///< where it is identified: "identified from rpm200 (0.62); not at ..."
  std::string bound;    ///< "below" | "above": not identified, but bounded on that side; "" none
};

/// Runs of one model level of a (two-level) calibration.
struct CalibrationLevel {
  std::string level;
  int runs = 0;
  double run_time_s = 0.0;  ///< summed model time of its runs
};

/// An objective or posterior landscape over two parameters.
struct CalibrationLandscape {
  std::string x_name, y_name;  ///< parameter names of the two axes (y empty: one parameter)
  std::string value_name;      ///< e.g. "log posterior" or "objective"
  std::vector<double> x;       ///< strictly increasing grid, nx values
  std::vector<double> y;       ///< strictly increasing grid, ny values; empty for one parameter
  std::vector<double> value;   ///< row-major over y: value[j * nx + i] at (x[i], y[j]); NaN allowed
                               ///< (one row of nx for a one-parameter fit)
  bool empty() const noexcept { return x.empty(); }
};

/// Measured against simulated value of one feature under one condition.
struct CalibrationFeature {
  std::string condition;
  std::string name;
  std::string unit;
  double measured = 0.0;
  double measured_sd = 0.0;  ///< NaN when unknown
  double simulated = 0.0;
};

/// What the report shows of a calibration.
struct CalibrationResult {
  std::string source;       ///< file it was read from
  std::string model_level;  ///< e.g. "equivalent_mass", "dem"
  double ci_level = 0.95;   ///< probability content of [ci_low, ci_high] ("credible_mass")
  bool complete = true;     ///< false: the calibration stopped before its budget was spent
  std::vector<CalibratedParameter> parameters;
  std::vector<std::string> correlation_names;
  std::vector<double> correlation;  ///< row-major k x k over correlation_names; empty if absent
  CalibrationLandscape landscape;
  std::vector<CalibrationFeature> features;
  std::vector<CalibrationLevel> levels;       ///< empty if absent
  std::vector<std::string> carried_features;  ///< "rpm200/radial_rms.ratio" that carried the fit
  std::string model_form;                     ///< the model-form check's message, "" if absent
  bool model_form_discrepancy = false;
  std::string verification;  ///< the emulator check's message, "" if none ran
  bool verification_failed = false;
};

/// Parses RESULT.json text; `source` names it in messages. Throws DataError naming the source
/// and the JSON path for a syntax error, a missing required key, a wrong type, a grid that is
/// not strictly increasing, a matrix of the wrong shape or ci_low > estimate > ci_high.
/// Accepts the calibration engine's spellings too: "credible_mass" for ci_level, a bare
/// correlation matrix over the parameters in order, "quantity" for the landscape value name,
/// an empty landscape grid for none.
CalibrationResult parse_calibration_result(std::string_view json_text, const std::string& source);
/// Reads and parses a file. Throws IoError if it cannot be read, else as above.
CalibrationResult load_calibration_result(const std::filesystem::path& path);

}  // namespace damprig::report
