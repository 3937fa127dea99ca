#pragma once
// Assembling an HTML report: each recording is analysed with the same analyze_recording call
// as `damprig analyze` (so every number in a table equals the analysis JSON), and what the
// charts need is reduced in C++ while the samples are at hand (min/max envelopes, spectrogram);
// then summarize() groups trials into conditions. The samples are never kept, so memory grows
// with the number of recordings, not with their length.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "damprig/analysis/order_tracking.hpp"
#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/analysis/spectral_metrics.hpp"
#include "damprig/analysis/statistics.hpp"
#include "damprig/analysis/trial_stats.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/report/report_calibration.hpp"
#include "damprig/report/report_decimation.hpp"
#include "damprig/report/report_spectrogram.hpp"
#include "damprig/report/report_speed_error.hpp"

namespace damprig::report {

// Names of the libraries this one builds on, used unqualified below.
using analysis::AnalysisProfile;
using analysis::AnalysisReport;
using analysis::analyze_recording;
using analysis::AnalyzeOptions;
using analysis::ChannelResult;
using analysis::ConditionResult;
using analysis::envelope;
using analysis::mean;
using analysis::MetricSummary;
using analysis::radial;
using analysis::RecordingResult;
using analysis::Reduction;
using analysis::summarize;
using analysis::velocity_rms_mm_s;

/// Recordings drawn over each other in the Overlays section: amplitude spectrum, PSD and
/// envelope spectrum. Each name is a recording's label, file name or file stem; `channel`
/// (a channel name or axis letter) keeps one channel, empty keeps all.
struct OverlaySpec {
  std::vector<std::string> recordings;
  std::string channel;
};

/// What the report keeps for drawing; none of these change a number in a table.
struct ReportOptions {
  std::string title = "damprig vibration report";
  std::size_t trace_buckets = 2000;    ///< min/max buckets per time trace (>= 1)
  std::size_t spectrum_points = 6000;  ///< points per amplitude spectrum or PSD chart (>= 1)
  double spectrum_max_hz = 0.0;        ///< highest plotted frequency; <= 0 = Nyquist
  bool spectrograms = true;            ///< compute a spectrogram of every recording
  SpectrogramSpec spectrogram;         ///< how it is cut
  std::vector<OverlaySpec> overlays;   ///< resolved by ReportBuilder::finish()
};

/// Chart data of one recording, kept after its samples are released.
struct RecordingPlots {
  std::vector<ChannelInfo> channels;      ///< as recorded
  std::vector<MinMaxEnvelope> envelopes;  ///< per channel, the raw record (DC included)
  bool has_spectrogram = false;
  Spectrogram spectrogram;      ///< radial (h + v power) or the first channel
  std::string spectrogram_of;   ///< what the spectrogram shows, e.g. "radial (x + y)"
  double duration_s = 0.0;      ///< record length
  std::size_t frames_lost = 0;  ///< samples lost in recorded gaps
};

/// A finished report: the analysis, the chart data, and the optional extra sections.
struct Report {
  ReportOptions options;
  AnalysisProfile profile;
  AnalysisReport analysis;
  std::vector<RecordingPlots> plots;  ///< parallel to analysis.recordings
  /// options.overlays resolved: indices into analysis.recordings, per overlay.
  std::vector<std::vector<std::size_t>> overlay_recordings;
  std::optional<CalibrationResult> calibration;
  std::optional<SpeedErrorTable> speed_vs_error;
  std::optional<SpeedErrorTable> validation;  ///< `damprig validate` result (parse_validation_json)
  std::string generated_utc;  ///< ISO-8601 time the report was assembled
};

/// Collects recordings one at a time, then summarises them into a Report.
class ReportBuilder {
 public:
  /// Throws ConfigError if an option is out of range (buckets, points or columns of 0).
  ReportBuilder(AnalysisProfile profile, ReportOptions options = {});

  /// Analyses `recording` (moved in; its samples are released on return) under the label
  /// used in every table, and keeps its chart data. `baseline` marks a --baseline file.
  /// Throws what analyze_recording throws (DataError, ConfigError) and DataError from the
  /// spectrogram of a record shorter than its segment length.
  void add(Recording recording, std::string label, bool baseline);

  /// Adds the calibration section.
  void set_calibration(CalibrationResult result) { calibration_ = std::move(result); }
  /// Adds the speed-vs-error section.
  void set_speed_vs_error(SpeedErrorTable table) { speed_vs_error_ = std::move(table); }
  /// Adds the validation section (the model against a published rig).
  void set_validation(SpeedErrorTable table) { validation_ = std::move(table); }

  /// Number of recordings added so far.
  std::size_t size() const noexcept { return results_.size(); }

  /// Groups trials into conditions with summarize() (same baseline rules as the analysis).
  /// Throws DataError if no recording and no calibration, speed-vs-error or validation table
  /// was added, and ConfigError if an overlay names a recording that was not added, a channel
  /// none of its recordings has, or fewer than two recordings.
  Report finish() &&;

 private:
  AnalysisProfile profile_;
  ReportOptions options_;
  std::vector<RecordingResult> results_;
  std::vector<RecordingPlots> plots_;
  std::vector<bool> baseline_;
  std::optional<CalibrationResult> calibration_;
  std::optional<SpeedErrorTable> speed_vs_error_;
  std::optional<SpeedErrorTable> validation_;
};

/// One chart of the report, as listed in its data document.
struct ReportPlotInfo {
  std::string id;    ///< element id suffix, e.g. "c0-spectrum"
  std::string kind;  ///< "xy" | "heatmap"
  std::string title;
};

/// The data document embedded in the HTML (every chart's series, markers, shading, warnings),
/// as compact JSON. Chart values are rounded to 6 significant digits; table values are not.
std::string report_data_json(const Report& report);
/// The charts the report draws, in page order.
std::vector<ReportPlotInfo> report_plots(const Report& report);
/// The whole self-contained HTML page: tables, the inlined uPlot library and CSS, the report
/// script and the data document. It makes no network request.
std::string render_report_html(const Report& report);

}  // namespace damprig::report
