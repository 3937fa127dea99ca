#pragma once
// Pieces shared by the data document (report_builder.cpp) and the HTML page (report_html.cpp).
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "damprig/report/report_builder.hpp"

namespace damprig::report::detail {

std::string_view asset_uplot_js() noexcept;
std::string_view asset_uplot_css() noexcept;
std::string_view asset_report_js() noexcept;
std::string_view asset_report_css() noexcept;
std::string_view uplot_version() noexcept;

/// How a scalar metric of RecordingResult::scalar_metrics() is shown.
struct MetricLabel {
  std::string label;
  std::string unit;
  bool main = true;  ///< in the main table (false: the "more metrics" table)
};
MetricLabel metric_label(const std::string& name, const RecordingResult& example);

/// Value of metric `name` for one recording (NaN if it has none), as summarize() reads it.
double metric_value(const RecordingResult& r, const std::string& name);

/// Index of the recording whose charts represent a condition: the first trial with a data
/// quality finding (so its warning stands at a trace that shows it), else the first trial.
std::size_t representative(const Report& report, const ConditionResult& c);

/// Damper description used to group conditions in the trend charts, e.g. "particles steel 48 %".
std::string damper_label(const RecordingMeta& meta);

/// How a recording label (a path as given on the command line) is shown: its file name.
std::string display_name(const std::string& label);

/// Data quality findings of a recording, one sentence per unclean channel.
std::vector<std::string> quality_findings(const RecordingResult& r);

/// The data document (see report_data_json).
nlohmann::json build_document(const Report& report);

}  // namespace damprig::report::detail
