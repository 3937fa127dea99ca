#pragma once
// Salvage of a damaged damprig HDF5 recording: a writer killed (kill -9, a crash), a full disk
// or file-size limit (ENOSPC, EFBIG) that truncated the file, a power cut. Every committed row,
// the gap table, the block table and the metadata that can still be read go into a new, clean
// file; the damaged one is only ever read. docs/file-format.md "Recovering a damaged file".
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace damprig::acquisition {

/// What recover_recording found and wrote.
struct RecoveryReport {
  std::filesystem::path input;
  std::filesystem::path output;
  /// "clean" (closed properly: the copy is exact), "unclosed" (the writer stopped without
  /// closing: killed, crashed, or still running) or "truncated" (shorter than its HDF5
  /// structure says: a full disk, a file-size limit, a crash while the file grew).
  std::string state;
  std::uint64_t file_bytes = 0;      ///< size of the damaged file
  std::uint64_t expected_bytes = 0;  ///< size its superblock records (base + end of file)
  double sample_rate_hz = 0.0;
  std::int64_t rows_committed = 0;   ///< /acq/counters: rows the writer had committed
  std::int64_t rows_recovered = 0;   ///< rows written to the output
  /// Committed rows whose storage lies past the truncation: lost. Rows past the committed
  /// count were never committed and are not counted as lost.
  std::int64_t rows_lost = 0;
  std::int64_t gaps_recovered = 0;
  std::int64_t blocks_recovered = 0;
  std::int64_t blocks_lost = 0;      ///< committed block rows beyond the truncation
  std::vector<std::string> notes;    ///< what else was found or assumed, one sentence each
};

/// Reads `damaged` and writes the recording it still holds to `output` (a new file written to
/// a temporary name and renamed into place; `damaged` is opened read-only and a working copy,
/// if one is needed, is made beside the output and removed). The output is a clean recording
/// (clean_close = 1) with the committed rows, gaps, block rows and metadata, and meta.extra
/// entries "recovery.*" saying where it came from and what was lost. Throws ConfigError if
/// output and input are one file, IoError if the file is not a damprig HDF5 recording or its
/// metadata cannot be read even after padding (the message says what was found).
RecoveryReport recover_recording(const std::filesystem::path& damaged,
                                 const std::filesystem::path& output);

}  // namespace damprig::acquisition
