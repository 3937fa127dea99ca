#pragma once
// Per-format readers and writers behind read_recording/write_recording. Writers write the
// exact path given (the caller supplies a temporary name and renames it).
#include <filesystem>

#include "damprig/acquisition/recording_io.hpp"

namespace damprig::acquisition::formats {

Recording read_sndfile(const std::filesystem::path& path);
/// Writes audio to `tmp_audio` and returns the sidecar JSON text for `final_path`.
std::string write_sndfile(const std::filesystem::path& tmp_audio,
                          const std::filesystem::path& final_path, FileFormat format,
                          const Recording& recording, const WriteOptions& options);

Recording read_csv(const std::filesystem::path& path, double given_rate_hz = 0.0);
/// Writes text to `tmp_csv` and returns the sidecar JSON text.
std::string write_csv(const std::filesystem::path& tmp_csv, const Recording& recording,
                      const WriteOptions& options);

void write_hdf5(const std::filesystem::path& path, const Recording& recording);

}  // namespace damprig::acquisition::formats
