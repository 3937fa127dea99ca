#pragma once
// Spectra of an analysis as tables a lab loads into its own tools: per recording and per
// condition (the trimmed mean over trials, bin by bin, with the rule of trial_stats.hpp),
// the whole-segment amplitude spectrum, the Welch PSD, the 1/3-octave levels and, with a
// tacho, the order spectrum. Every column names its unit. The tables are plain data; the CLI
// writes them as CSV (export_csv) and HDF5 (acquisition::write_tables_h5).
#include <string>
#include <vector>

#include "damprig/analysis/procedure.hpp"
#include "damprig/common/data_table.hpp"

namespace damprig::analysis {

/// One table: group "recordings/<stem>" or "conditions/<id>", name amplitude | psd |
/// third_octave | orders.
using ExportTable = DataTable;

/// The tables of a report. Amplitude spectra need AnalyzeOptions::keep_amplitude_spectrum and
/// order spectra AnalyzeOptions::keep_order_spectrum; tables whose data were not kept are left
/// out. Conditions get the bin-by-bin trimmed mean of trials with spectra of equal length
/// (trials of another length are left out of that table, and its description says so).
std::vector<ExportTable> export_tables(const AnalysisReport& report);

/// A table as CSV: a header of "name [unit]" cells, then one row per bin; numbers with 17
/// significant digits, NaN as an empty cell.
std::string export_csv(const ExportTable& table);

/// File-name stem of a table: group and name joined by '_', characters outside [A-Za-z0-9._-]
/// replaced by '_' (e.g. "recordings_trial01_psd").
std::string export_stem(const ExportTable& table);

}  // namespace damprig::analysis
