#pragma once
// The recorder: a reader thread per driver feeds a bounded SPSC ring; the calling thread
// drains it into an HDF5 recording (RecordingWriter, SWMR), committing at least once a
// second. Nothing is lost silently: a full ring, a device overrun or network loss each
// become exact gap records, and counts of everything are in the file and the result.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/common/driver.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// A snapshot for the live view, delivered about `progress_period_s` apart.
struct RecorderProgress {
  std::int64_t frames = 0;    ///< rows written (samples and gap rows)
  double elapsed_s = 0.0;     ///< recorded time, frames / rate
  double target_s = 0.0;      ///< requested duration; 0 = until stopped
  double wall_s = 0.0;        ///< wall-clock time since start
  std::vector<double> level;  ///< per channel: peak |x| of the last period, unit of the channel
  std::vector<double> running_rms;  ///< per channel: RMS since start (valid samples)
  std::int64_t frames_lost = 0;
  std::int64_t duplicates = 0;
  std::int64_t ring_overruns = 0;  ///< blocks dropped because the writer fell behind
};

/// How a recording ended.
enum class RecorderStop {
  kDuration,      ///< the requested duration was reached
  kInterrupted,   ///< the stop flag was raised (SIGINT/SIGTERM)
  kEndOfStream,   ///< the source ended (file replay, finite generator)
  kDisconnected,  ///< the device went away; what arrived is saved
  kTimeout,       ///< no data for longer than the no-data timeout
  kStorageFull,   ///< the disk or the file-size limit left less than the reserve; file closed
                  ///< cleanly
};
const char* to_string(RecorderStop s) noexcept;

struct RecorderOptions {
  double duration_s = 20.0;        ///< 0 = until stopped or the source ends
  std::size_t ring_blocks = 1024;  ///< ring capacity in driver reads
  double progress_period_s = 0.5;  ///< how often on_progress is called
  double no_data_timeout_s = 5.0;  ///< a live source silent this long ends the recording
  /// Stop cleanly (RecorderStop::kStorageFull) when free disk space or the process file-size
  /// limit (RLIMIT_FSIZE) leaves less than this many bytes; 0 = 2 chunks + 64 KiB (the staged
  /// chunk, one more, and the summary written at close). A write that fails anyway (the disk
  /// filled from elsewhere) throws IoError; HDF5 1.10 then leaves a file shorter than its
  /// superblock records, which the reader refuses as truncated.
  std::int64_t storage_reserve_bytes = 0;
  /// Recorders that write to the same storage at once (a parallel campaign): the reserve is
  /// kept once for each, so that none of them hits a full disk mid-chunk.
  int concurrent_recorders = 1;
  RecordingWriterOptions writer;                             ///< chunking, fdatasync cadence, SWMR
  std::function<void(const RecorderProgress&)> on_progress;  ///< called on the writer thread
  const std::atomic<bool>* stop = nullptr;  ///< raised by a signal handler to stop cleanly
};

struct RecorderResult {
  RecorderStop stop = RecorderStop::kDuration;
  std::filesystem::path path;
  std::int64_t frames = 0;       ///< rows in the file
  std::int64_t frames_lost = 0;  ///< rows that are gaps
  std::vector<Gap> gaps;
  std::int64_t duplicates = 0;
  std::int64_t ring_overruns = 0;
  std::int64_t blocks = 0;  ///< blocks written, = rows of the block table /acq/blocks
  double wall_s = 0.0;
  std::vector<double> rms;  ///< per channel, valid samples
};

/// Records from `driver` (not yet started) into `path`. Metadata: the source's own
/// (Driver::source_metadata) overlaid by `meta` wherever `meta` sets a value. Throws
/// IoError if the file cannot be written — the file then holds every sample committed
/// before the failure and stays readable — and DeviceError if the driver cannot start.
RecorderResult record(Driver& driver, const std::filesystem::path& path, RecordingMeta meta,
                      const RecorderOptions& options);

/// Merges metadata: every field `over` sets (non-empty string, finite number, non-zero
/// count) replaces the one in `base`.
RecordingMeta merge_meta(RecordingMeta base, const RecordingMeta& over);

}  // namespace damprig::acquisition
