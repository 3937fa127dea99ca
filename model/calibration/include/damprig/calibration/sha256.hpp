#pragma once
// SHA-256 (FIPS 180-4) of files and byte strings, for the provenance of measured data.
#include <filesystem>
#include <string>
#include <string_view>

namespace damprig::calibration {

/// Lower-case hex SHA-256 of `bytes`.
std::string sha256_hex(std::string_view bytes);
/// Lower-case hex SHA-256 of a file's contents, read in 1 MiB chunks. Throws IoError.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace damprig::calibration
