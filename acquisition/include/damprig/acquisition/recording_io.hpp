#pragma once
// Reading and writing whole recordings in every supported format. HDF5 is the record of
// truth (layout in docs/file-format.md); WAV/FLAC and CSV are import/export formats whose
// damprig metadata travels in a JSON sidecar so that nothing is lost silently.
#include <filesystem>

#include "damprig/acquisition/block_table.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// Formats known by file extension: .h5/.hdf5, .wav, .flac, .csv/.txt.
enum class FileFormat { kHdf5, kWav, kFlac, kCsv };

/// Format from the file extension. Throws IoError naming the file and the known extensions.
FileFormat format_from_path(const std::filesystem::path& path);

/// Options for writing; fields a format cannot honour are rejected, never ignored.
struct WriteOptions {
  /// Sample storage for WAV/FLAC: "float" (32-bit float, WAV only), "pcm16", "pcm24".
  std::string pcm = "float";
  /// |value| in the channel unit that maps to PCM full scale; 0 = choose from the data
  /// (the peak, rounded up) and record it in the sidecar.
  double pcm_full_scale = 0.0;
  /// CSV: write a leading time column in s.
  bool csv_time_column = true;
};

/// Reads any supported recording. A crashed or still-growing HDF5 recording is read up to
/// its last committed sample. Throws IoError (missing, truncated, corrupt) or DataError
/// (inconsistent channel counts, non-numeric cells, bad sample rate) naming file and location.
Recording read_recording(const std::filesystem::path& path);

/// Reads the block table `/acq/blocks` of an HDF5 recording: one row per block the
/// recorder read from its driver, with host (and device) read times. Only rows whose samples
/// are committed are returned, so a crashed file gives the rows of its committed samples.
/// Recordings written whole (write_recording, convert), files from before the table and the
/// other formats have no rows (WAV/FLAC/CSV: an empty table, nominal_rate_hz 0). Throws
/// IoError like read_recording.
BlockTable read_block_table(const std::filesystem::path& path);

/// Writes a whole recording, format chosen by extension. The output appears only when
/// complete (written to a temporary name in the same folder, then renamed), so a failure
/// never leaves a partial file that looks whole. Throws IoError.
void write_recording(const std::filesystem::path& path, const Recording& recording,
                     const WriteOptions& options = {});

}  // namespace damprig::acquisition
