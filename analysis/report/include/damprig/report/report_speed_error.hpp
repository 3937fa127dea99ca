#pragma once
// A speed-vs-error table of model runs (--speed-vs-error), read from JSON or from a markdown
// pipe table. The JSON schema is documented in docs/report.md.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace damprig::report {

/// One column of the table.
struct SpeedErrorColumn {
  std::string key;    ///< key of the column in each row
  std::string label;  ///< header text
  std::string unit;   ///< "" if none
};

/// One cell: a number when it parses as one, else text.
struct SpeedErrorCell {
  bool is_number = false;
  double number = 0.0;
  std::string text;
};

/// The table, and optionally which columns a chart plots against each other.
struct SpeedErrorTable {
  std::string source;
  std::string title;
  std::vector<SpeedErrorColumn> columns;
  std::vector<std::vector<SpeedErrorCell>> rows;  ///< rows x columns
  std::string plot_x, plot_y;                     ///< column keys; empty: no chart
  std::string plot_series;  ///< column key grouping rows into series; may be empty
  bool log_x = false, log_y = false;
  std::vector<std::string> notes;  ///< lines printed under the table
};

/// Parses JSON text (schema in docs/report.md). Throws DataError naming source and JSON path.
SpeedErrorTable parse_speed_error_json(std::string_view text, const std::string& source);
/// Parses the first markdown pipe table of `text` (header row, separator row, body rows).
/// Throws DataError if there is none or a row has the wrong number of cells.
SpeedErrorTable parse_speed_error_markdown(std::string_view text, const std::string& source);
/// Reads a .json or .md file. Throws IoError if unreadable or of another extension.
SpeedErrorTable load_speed_error_table(const std::filesystem::path& path);

/// The result of `damprig validate` (docs/validation.md) as a table: row, quantity, unit,
/// paper, model, ratio, kind, level, with paper against model charted per quantity; the notes
/// say which rows identified the scene, the beads' slip and lift numbers, and why a row has no
/// model value. Throws DataError naming source and JSON path.
SpeedErrorTable parse_validation_json(std::string_view text, const std::string& source);
/// Reads a validation result (.json). Throws IoError if unreadable.
SpeedErrorTable load_validation_table(const std::filesystem::path& path);

}  // namespace damprig::report
