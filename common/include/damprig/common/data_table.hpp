#pragma once
// A named table of equal-length columns with units: the form in which spectra leave damprig
// (analysis builds them, acquisition writes them as HDF5, the CLI as CSV).
#include <string>
#include <vector>

namespace damprig {

struct DataTable {
  std::string group;  ///< where it belongs, e.g. "recordings/trial01" or "conditions/c1"
  std::string name;   ///< what it holds, e.g. "psd"
  std::vector<std::string> columns;
  std::vector<std::string> units;         ///< one per column
  std::vector<std::vector<double>> data;  ///< data[column][row]
  std::string description;                ///< one sentence: what the rows are
};

}  // namespace damprig
