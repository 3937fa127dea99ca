#pragma once
// A named table of equal-length columns with units: the form in which spectra leave damprig
// (analysis builds them, acquisition writes them as HDF5, the CLI as CSV).
#include <string>
#include <utility>
#include <vector>

namespace damprig {

struct DataTable {
  std::string group;  ///< where it belongs, e.g. "recordings/trial01" or "conditions/c1"
  std::string name;   ///< what it holds, e.g. "psd"
  std::vector<std::string> columns;
  std::vector<std::string> units;         ///< one per column
  std::vector<std::vector<double>> data;  ///< data[column][row]
  std::string description;                ///< one sentence: what the rows are
  /// Facts about the whole table (e.g. the shaft speed the order column was computed at):
  /// HDF5 attributes, and the description's tail in CSV-only tools.
  std::vector<std::pair<std::string, double>> numbers;
  std::vector<std::pair<std::string, std::string>> texts;
};

}  // namespace damprig
