#pragma once
// What a person may name where recordings are expected: files, a campaign manifest, or a
// folder (its campaign.json if it has one, else its .h5 recordings in name order).
#include <filesystem>
#include <string>
#include <vector>

namespace damprig::cli {

/// Expands inputs to recording paths. Throws IoError for a folder with no recording or a
/// manifest that is not a damprig campaign manifest.
std::vector<std::filesystem::path> expand_recordings(const std::vector<std::string>& inputs);

}  // namespace damprig::cli
