#pragma once
// Reading and writing whole recordings in every supported format. HDF5 is the record of
// truth (layout in docs/file-format.md); WAV/FLAC and CSV are import/export formats whose
// damprig metadata travels in a JSON sidecar so that nothing is lost silently.
#include <filesystem>

#include "damprig/acquisition/block_table.hpp"
#include "damprig/common/numbers.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// Formats known by file extension: .h5/.hdf5, .wav, .flac, .csv/.txt, .mat (MATLAB v5 and
/// v7.3) and .uff/.unv (Universal File Format dataset 58, read only).
enum class FileFormat { kHdf5, kWav, kFlac, kCsv, kMat, kUff };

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
  /// Precision of float storage (HDF5, float WAV, CSV text): "" = the recording's own
  /// (Recording::sample_type), "float32" or "float64". PCM storage ignores it.
  std::string sample_type;
  /// MAT: file version, "7.3" (HDF5-based, no size limit) or "5" (read by every MATLAB and by
  /// scipy.io.loadmat; 2 GB per variable).
  std::string mat_version = "7.3";
};

/// The sample type WriteOptions::sample_type asks for; throws ConfigError for another word.
SampleType resolved_sample_type(const WriteOptions& options, const Recording& recording);

/// What a person states about a file on the command line (`--rate`, `--rpm`, ...). Every set
/// field overrides what the file or its sidecar says; unset fields change nothing.
struct ReadOptions {
  std::string dataset;              ///< HDF5 from other software: the samples dataset
  double sample_rate_hz = 0.0;      ///< samples per second; 0 = the file's
  double rpm = kNaN;                ///< speed of the shaft the rpm refers to (the input's)
  int pinion_teeth = 0;             ///< teeth of the driving gear; 0 = the file's
  int gear_teeth = 0;               ///< teeth of the driven gear; 0 = the file's
  /// Axis role per channel in channel order, comma-separated: x, y, z, t (a once-per-rev
  /// tacho) or - (none). Empty = the file's.
  std::string channels;
  /// Unit the values are in: m/s^2, g or mV (with a sensitivity). Empty = the file's.
  std::string unit;
  double sensitivity_mv_per_g = 0.0;  ///< for mV values; 0 = the file's
  double sensor_range = 0.0;          ///< |value| at which the input clips, in `unit`; 0 = the file's
  /// CSV: lines before the header (title and metadata lines); -1 = detect them.
  int skip_rows = -1;
  /// CSV: the time column, by header name or 1-based number; "none" = there is none; empty =
  /// the first column with a time-like name (Time, t_s, Time (s), ...).
  std::string time_column;
  bool any() const noexcept;
};

/// For a program's main(), before anything else touches HDF5: HDF5 never prints its error
/// stack (every failure becomes a damprig error naming the file), and it does not tear itself
/// down at exit. A file whose writes failed (a full disk) cannot be closed; the library's
/// teardown would retry, print "infinite loop closing library" and can crash.
void prepare_hdf5_for_process() noexcept;

/// Reads any supported recording. A crashed or still-growing HDF5 recording is read up to
/// its last committed sample; an HDF5 file from other software is read from its samples
/// dataset (hdf5 import, docs/file-format.md). Values in g, or in mV with a sensitivity, are
/// converted to m/s^2. `options` then override the metadata; what was given or converted is
/// kept in meta.extra under "given.*" and "import.*". Throws IoError (missing, truncated,
/// corrupt), DataError (inconsistent channel counts, non-numeric cells, bad sample rate) and
/// ConfigError (options that do not fit the file) naming file and location.
Recording read_recording(const std::filesystem::path& path, const ReadOptions& options = {});

/// The conversion and overrides of read_recording on a recording already in memory.
void apply_read_options(Recording& recording, const ReadOptions& options, const std::string& where);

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
