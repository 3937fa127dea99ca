#pragma once
// Streaming HDF5 writer for the recorder and the simulator: samples are appended block by
// block to a file that stays readable, by damprig and by h5py, even if the process is
// killed mid-write. Layout, write order and crash behaviour: docs/file-format.md.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "damprig/acquisition/block_table.hpp"
#include "damprig/acquisition/channel_summary.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/common/signal_block.hpp"

namespace damprig::acquisition {

/// How a RecordingWriter lays out and commits its file.
struct RecordingWriterOptions {
  /// Rows per HDF5 chunk and per automatic commit; 0 = one second (round(sample rate)).
  /// Must be in [1, 2^24] when given.
  std::int64_t chunk_frames = 0;
  /// Call fdatasync on the file descriptor after every n-th commit, so committed samples
  /// survive a power cut and not only a killed process; 0 = never (the page cache is
  /// written back by the kernel, typically within 30 s). Must be >= 0. The default, every
  /// commit (once per second of signal), cost ~7.5 ms per call here (docs/file-format.md).
  int fdatasync_every = 1;
  /// Single-writer/multiple-reader mode (HDF5 SWMR): readers may open the file while it
  /// grows and a crashed file keeps every committed sample. Off only for whole-file writes.
  bool swmr = true;
  /// Shuffle + deflate level 1..9 for the samples; 0 = none. Measured in
  /// docs/file-format.md: small gain on vibration data, kept off by default.
  int deflate_level = 0;
  /// Fill an empty meta.software_version / git_hash with this build's and an empty
  /// start_time_utc with the current time. Off for copies of existing recordings, so that a
  /// write -> read round trip returns the metadata unchanged.
  bool stamp_provenance = true;
  /// Sample type of /data/accel. float32 (the default) holds a 24-bit ADC's counts exactly
  /// at half the size; float64 keeps a double-precision source (another program's float64
  /// file, a simulation) bit for bit.
  SampleType sample_type = SampleType::kFloat32;
  /// Stored as /acq/blocks@source_paced: the blocks come from a source that delivers at the
  /// real rate, so their host times follow the sample clock (see BlockTable).
  bool source_paced = false;
};

/// A write to the recording failed (a full disk, the file-size limit, an I/O error): the
/// message names the file, the cause and the frames the file keeps; `cause` and
/// `frames_committed` let a caller say more (or less) than that.
class StorageError : public IoError {
 public:
  StorageError(const std::string& what, std::string cause, std::int64_t frames_committed)
      : IoError(what), cause(std::move(cause)), frames_committed(frames_committed) {}
  std::string cause;
  std::int64_t frames_committed;
};

/// Appends SignalBlocks to one HDF5 recording.
///
/// Write order: every group, dataset and attribute is created and flushed first, then SWMR
/// writing starts. Samples are staged in memory and committed at each chunk boundary (and
/// on flush()): the rows are written and flushed, then `/acq/counters[0]`
/// (frames_committed) is updated and flushed, so the counter never exceeds the rows on disk.
/// close() finalises the SWMR session, reopens the file normally and writes `/summary`
/// (n_frames, duration, clean_close = 1, frames_lost, per-channel RMS/peak/min/max/NaN).
///
/// Time base: row r of `/data/accel` holds sample index first_sample_index + r. Lost
/// samples are declared with add_gap(); their rows are filled with NaN.
///
/// Block table: append(block, time) also lists the block in `/acq/blocks`. A row is written
/// at the first commit that covers all of the block's samples, and `/acq/counters[3]`
/// (n_blocks) is updated with frames_committed, so a reader never sees a row whose samples
/// are not on disk.
///
/// Not thread-safe: one thread appends. Failing HDF5 calls throw IoError naming the file; a
/// failed write (disk full, ...) throws StorageError, after which the writer writes nothing
/// more and every call throws the same error: the file keeps the frames committed before it.
class RecordingWriter {
 public:
  /// Creates `path` (truncating an existing file) with the metadata and channels (see
  /// RecordingWriterOptions::stamp_provenance). Throws ConfigError
  /// for bad options, DataError if sample_rate_hz is not finite and > 0 or there is no
  /// channel, IoError if the file cannot be created.
  RecordingWriter(const std::filesystem::path& path, const RecordingMeta& meta,
                  std::vector<ChannelInfo> channels, double sample_rate_hz,
                  std::int64_t first_sample_index = 0, RecordingWriterOptions options = {});
  /// Closes the file if close() was not called; errors are logged, never thrown.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Declares lost samples. A gap starting at next_sample_index() fills its rows with NaN
  /// and advances next_sample_index() by its length; a gap lying wholly inside rows already
  /// appended (the caller wrote NaN itself) is only listed. Throws DataError otherwise
  /// (length <= 0, or a gap that starts in the future or overlaps the end).
  void add_gap(const Gap& gap);

  /// Appends a block. Its first_sample_index must equal next_sample_index(), its channel
  /// count and rate must match the file. Throws DataError otherwise, IoError if a commit
  /// fails. Allocates nothing; converts to the file's sample type (NaN and Inf are kept).
  void append(const SignalBlock& block);
  /// As append(block), and lists the block with its read times in `/acq/blocks` (nothing is
  /// listed for an empty block). Allocates nothing once the row staging has warmed up.
  void append(const SignalBlock& block, const BlockTime& time);

  /// Commits every staged row now (partial chunk included) and applies the fdatasync policy.
  void flush();

  /// Commits, ends the SWMR session and writes `/summary`. Idempotent. Throws IoError.
  void close();

  /// Sample index the next append() must start at.
  std::int64_t next_sample_index() const noexcept;
  /// Rows appended so far (samples and NaN gap rows), committed or not.
  std::int64_t frames_appended() const noexcept;
  /// Rows a reader is guaranteed to find after a crash.
  std::int64_t frames_committed() const noexcept;
  /// Rows of `/acq/blocks` a reader is guaranteed to find after a crash.
  std::int64_t blocks_committed() const noexcept;
  /// Statistics of channel `c` over every row appended so far (what close() stores in
  /// `/summary`; NaN gap rows are counted as NaN and left out of the figures).
  ChannelSummary channel_summary(std::size_t c) const;
  /// Number of fdatasync calls made so far.
  std::int64_t fdatasync_count() const noexcept;
  const std::filesystem::path& path() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace damprig::acquisition
