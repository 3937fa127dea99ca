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

/// Uses options.sample_rate_hz (when the file gives no rate), skip_rows and time_column.
Recording read_csv(const std::filesystem::path& path, const ReadOptions& options);
/// Writes text to `tmp_csv` and returns the sidecar JSON text.
std::string write_csv(const std::filesystem::path& tmp_csv, const Recording& recording,
                      const WriteOptions& options);

void write_hdf5(const std::filesystem::path& path, const Recording& recording,
                SampleType sample_type);

/// MATLAB v5 or v7.3 (docs/file-format.md "MATLAB"): a damprig export (a numeric `samples`
/// matrix and a `damprig` metadata struct), or any file with one 2-D numeric matrix (or the
/// one named by options.dataset) and a rate from a scalar fs/sample_rate/... or a time vector.
/// options.dataset names the variable, options.sample_rate_hz stands in for a missing rate.
Recording read_mat(const std::filesystem::path& path, const ReadOptions& options);
/// Writes a .mat file (options.mat_version "7.3" or "5") with the samples and a metadata struct.
void write_mat(const std::filesystem::path& path, const Recording& recording,
               const WriteOptions& options);

/// Universal File Format (UFF/UNV) dataset 58: function records (time histories, and FRFs
/// read as their magnitude is not a recording, so those are refused naming `damprig frf`).
Recording read_uff(const std::filesystem::path& path);

}  // namespace damprig::acquisition::formats
