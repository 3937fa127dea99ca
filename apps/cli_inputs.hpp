#pragma once
// What a person may name where recordings are expected: files, a campaign manifest, or a
// folder (its campaign.json if it has one, else its .h5 recordings in name order).
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/analysis/profile.hpp"

namespace damprig::cli {

/// Expands inputs to recording paths. Throws IoError for a folder with no recording or a
/// manifest that is not a damprig campaign manifest.
std::vector<std::filesystem::path> expand_recordings(const std::vector<std::string>& inputs);

/// The analysis profile `damprig analyze` and `damprig report` use: the file (empty: the
/// built-in chung2023) with the --set overrides applied. With overrides, the source names them
/// and the description (the file's prose, which no override rewrites) says it was changed.
analysis::AnalysisProfile load_analysis_profile(const std::string& file,
                                                const std::vector<std::string>& overrides);

/// The metadata a person may give for files from other software, on every command that
/// reads recordings: --rate, --rpm, --pinion-teeth, --gear-teeth, --channels, --unit,
/// --sensitivity, --sensor-range, --dataset (acquisition::ReadOptions).
void add_read_options(CLI::App* cmd, acquisition::ReadOptions& options);

}  // namespace damprig::cli
